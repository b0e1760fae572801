#pragma once
// Writes an NDI .rom image from a ToolGeometry, so that a tool defined only by our JSON marker
// geometry (tool_geometry_json.h) can be uploaded with PVWR like one from 6D Architect.
//
// Layout: shared/ref/ndi-combined-api.md §8, the same offsets ParseRom (rom_file.h) reads.
// Fields the geometry does not carry get the values NDI's own files hold: byte 8 = 1, the float
// at 64 = 10.0, no LEDs (31), no tool-in-port diode (8), byte 612 = 9, every marker on face 1 and
// in group 1, marker type 41 (passive sphere, 880 nm) when the geometry leaves it 0.

#include "ndi/tool_geometry.h"

#include <cstdint>
#include <vector>

namespace ostnav::ndi {

// The kRomSize-byte image with its checksum set; ParseRom reads it back to the same markers
// (as float32), normals, minimum markers, maximum error, identity and names. Throws
// ToolDefinitionError naming the tool and the reason for what a .rom cannot hold: fewer than 3
// or more than 20 markers, a normal count that differs from the marker count (none is allowed),
// a minimum marker count outside 1..count, a non-finite number, a negative maximum error, a
// maximum marker angle outside 0-255 degrees, a manufacturer over 12 or a part number over 20
// characters.
std::vector<std::uint8_t> BuildRom(const ToolGeometry& geometry);

}  // namespace ostnav::ndi
