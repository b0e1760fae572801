#pragma once
// Our own marker geometry definition in JSON, for tools that have no NDI .rom (or to read one
// without a binary file). It loads into the same ToolGeometry as a .rom. Example:
//
//   {
//     "name": "Stylus",                      required, non-empty
//     "part_number": "8700340",              optional
//     "markers_mm": [[0, 0, 0], [0, 0, 50], [0, 25, 100], [0, -25, 135]],   required, 3-20
//     "normals": [[1, 0, 0], [1, 0, 0], [1, 0, 0], [1, 0, 0]],              optional, one each
//     "minimum_markers": 3,                  optional, default: every marker
//     "max_fit_error_mm": 0.75,              optional, default 0.75
//     "max_marker_angle_deg": 90             optional, default 90 (degrees at the edge)
//   }
//
// Unknown keys are an error (a misspelt optional key must not be silently ignored).

#include "ndi/tool_geometry.h"

#include <filesystem>
#include <string>
#include <string_view>

namespace ostnav::ndi {

// Parses a definition; `source` names it in errors. Throws ToolDefinitionError naming the
// source, the field and the reason for bad JSON, a missing or mistyped field, or an unknown key;
// throws RefusedInput for geometry no tracker can use: fewer than 3 or more than 20 markers, two
// markers closer than kMinimumMarkerSpacingMm, or all markers on one line (no 6-DOF pose).
ToolGeometry ParseToolGeometryJson(std::string_view text, std::string_view source);
ToolGeometry LoadToolGeometryJson(const std::filesystem::path& path);

// The definition as JSON in the format above (a .rom converted to our format, for instance).
std::string ToolGeometryToJson(const ToolGeometry& geometry);

// Marker spheres are about 11.5 mm across: centres closer than this are a typo, not a tool.
inline constexpr double kMinimumMarkerSpacingMm = 1.0;
// Markers within this distance of the line through the two farthest apart are collinear.
inline constexpr double kCollinearToleranceMm = 0.5;

}  // namespace ostnav::ndi
