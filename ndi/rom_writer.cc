#include "ndi/rom_writer.h"

#include "ndi/rom_file.h"
#include "ndi/rom_layout.h"

#include <bit>
#include <cmath>
#include <string>

namespace ostnav::ndi {
namespace {

using namespace rom_layout;  // the field offsets (ndi/rom_layout.h)
constexpr std::uint8_t kPassiveSphere880nm = 41;
constexpr std::uint8_t kNoLed = 31;
constexpr std::uint8_t kNoPortDiode = 8;

class RomImage {
 public:
  std::vector<std::uint8_t> bytes = std::vector<std::uint8_t>(kRomSize, 0);

  void U16(std::size_t at, std::uint16_t value) { UInt(at, value, 2); }
  void U32(std::size_t at, std::uint32_t value) { UInt(at, value, 4); }
  void F32(std::size_t at, double value) {
    U32(at, std::bit_cast<std::uint32_t>(static_cast<float>(value)));
  }
  void Vec3(std::size_t at, const Eigen::Vector3d& v) {
    for (int k = 0; k < 3; ++k) F32(at + 4 * static_cast<std::size_t>(k), v[k]);
  }
  void Ascii(std::size_t at, const std::string& text) {
    for (std::size_t i = 0; i < text.size(); ++i)
      bytes[at + i] = static_cast<std::uint8_t>(text[i]);
  }

 private:
  void UInt(std::size_t at, std::uint32_t value, int length) {
    for (int i = 0; i < length; ++i) {
      bytes[at + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(value >> (8 * i));
    }
  }
};

[[noreturn]] void Fail(const ToolGeometry& geometry, const std::string& reason) {
  std::string message = "tool '";
  message += geometry.name;
  message += "': cannot write a .rom: ";
  message += reason;
  throw ToolDefinitionError(message);
}

void Check(const ToolGeometry& g) {
  const std::size_t count = g.markers_mm.size();
  if (count < 3 || count > kMaxMarkers) {
    Fail(g, std::to_string(count) + " markers, a .rom holds 3-20");
  }
  if (!g.marker_normals.empty() && g.marker_normals.size() != count) {
    Fail(g, std::to_string(g.marker_normals.size()) + " normals for " + std::to_string(count) +
                " markers");
  }
  if (g.minimum_markers < 1 || g.minimum_markers > static_cast<int>(count)) {
    Fail(g, "minimum marker count " + std::to_string(g.minimum_markers) + " is outside 1-" +
                std::to_string(count));
  }
  for (std::size_t i = 0; i < count; ++i) {
    const bool normal_finite = g.marker_normals.empty() || g.marker_normals[i].allFinite();
    if (!g.markers_mm[i].allFinite() || !normal_finite) {
      Fail(g, "marker " + std::to_string(i + 1) + " has a non-finite position or normal");
    }
  }
  if (!std::isfinite(g.max_fit_error_mm) || g.max_fit_error_mm < 0) {
    Fail(g, "maximum 3D error is not a non-negative number");
  }
  const double angle_deg = g.max_marker_angle_rad * 180.0 / 3.14159265358979323846;
  if (!std::isfinite(angle_deg) || angle_deg < 0 || std::lround(angle_deg) > 255) {
    Fail(g, "maximum marker angle is outside 0-255 degrees");
  }
  if (g.manufacturer.size() > kManufacturerLength) {
    Fail(g, "manufacturer '" + g.manufacturer + "' is longer than 12 characters");
  }
  if (g.part_number.size() > kPartNumberLength) {
    Fail(g, "part number '" + g.part_number + "' is longer than 20 characters");
  }
}

}  // namespace

std::vector<std::uint8_t> BuildRom(const ToolGeometry& geometry) {
  Check(geometry);
  const std::size_t count = geometry.markers_mm.size();
  RomImage rom;
  rom.Ascii(0, "NDI");
  rom.bytes[kAlwaysOneOffset] = 1;
  rom.bytes[kSubtypeOffset] = geometry.subtype;
  rom.bytes[kMainTypeOffset] = geometry.main_type;
  rom.U16(kRevisionOffset, geometry.revision);
  rom.U32(kSerialOffset, geometry.serial_number);
  rom.bytes[kMaxAngleOffset] = static_cast<std::uint8_t>(
      std::lround(geometry.max_marker_angle_rad * 180.0 / 3.14159265358979323846));
  rom.bytes[kMarkerCountOffset] = static_cast<std::uint8_t>(count);
  rom.bytes[kMinimumMarkersOffset] = static_cast<std::uint8_t>(geometry.minimum_markers);
  rom.F32(kMaxErrorOffset, geometry.max_fit_error_mm);
  rom.F32(kUnknownFloatOffset, 10.0);
  for (std::size_t i = 0; i < count; ++i) {
    rom.Vec3(kPositionsOffset + 12 * i, geometry.markers_mm[i]);
    if (!geometry.marker_normals.empty()) {
      rom.Vec3(kNormalsOffset + 12 * i, geometry.marker_normals[i]);
    }
    rom.bytes[kFaceNumbersOffset + i] = 1;
    rom.bytes[kGroupNumbersOffset + i] = 1;
  }
  for (std::size_t i = 0; i < 4; ++i) rom.bytes[kLedsOffset + i] = kNoLed;
  rom.bytes[kPortDiodeOffset] = kNoPortDiode;
  rom.Ascii(kManufacturerOffset, geometry.manufacturer);
  rom.Ascii(kPartNumberOffset, geometry.part_number);
  rom.bytes[kUnknownByteOffset] = 9;
  rom.bytes[kMarkerTypeOffset] =
      geometry.marker_type != 0 ? geometry.marker_type : kPassiveSphere880nm;
  rom.U16(kChecksumOffset, RomChecksum(rom.bytes));
  return rom.bytes;
}

}  // namespace ostnav::ndi
