#pragma once
// A passive tool's marker geometry, however it was defined: an NDI .rom file (rom_file.h) or our
// own JSON definition (tool_geometry_json.h) load into this one type. The simulator places
// markers from it; the driver checks PHINF's identity against it.
//
// Frame: the tool's own frame (the frame whose pose the tracker reports as tool_to_tracker).
// Units: mm, radians.

#include <Eigen/Core>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace ostnav::ndi {

// A tool definition that cannot be read: names the file (or source), the field and the reason.
class ToolDefinitionError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ToolGeometry {
  std::string name;                             // what users call it; a .rom gives its part number
  std::string part_number;                      // trailing padding removed; may be empty
  std::string manufacturer;                     // trailing padding removed; may be empty
  std::vector<Eigen::Vector3d> markers_mm;      // marker centres in the tool frame
  std::vector<Eigen::Vector3d> marker_normals;  // one per marker; zero where none is defined
  int minimum_markers = 3;                      // markers needed in view for a pose
  double max_marker_angle_rad = 1.5707963267948966;  // off-normal angle a marker is seen to
  double max_fit_error_mm = 0.75;                    // the device rejects fits worse than this
  // Identity as in PHINF 0001 (0 when unknown, e.g. from JSON).
  std::uint8_t main_type = 0;  // 01 reference, 02 probe, ...
  std::uint8_t subtype = 0;
  std::uint16_t revision = 0;
  std::uint32_t serial_number = 0;
  std::uint8_t marker_type = 0;  // PHINF 0010 byte: 0x29 = passive sphere, 880 nm
};

// Distance between markers i and j in mm.
double MarkerDistanceMm(const ToolGeometry& geometry, std::size_t i, std::size_t j);

}  // namespace ostnav::ndi
