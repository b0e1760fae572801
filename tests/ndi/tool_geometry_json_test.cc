// Our JSON marker geometry: loads into the same ToolGeometry as a .rom; bad files name the
// field; degenerate geometry is refused.
#include "ndi/tool_geometry_json.h"

#include "core/refused_input.h"
#include "ndi/rom_file.h"

#include <gtest/gtest.h>

namespace ostnav::ndi {
namespace {

constexpr char kStylus[] = R"({
  "name": "Stylus",
  "part_number": "8700340",
  "markers_mm": [[0, 0, 0], [0, 0, 50], [0, 25, 100], [0, -25, 135]],
  "minimum_markers": 3,
  "max_marker_angle_deg": 60
})";

TEST(ToolGeometryJson, ParsesAllFields) {
  const ToolGeometry g = ParseToolGeometryJson(kStylus, "stylus.json");
  EXPECT_EQ(g.name, "Stylus");
  EXPECT_EQ(g.part_number, "8700340");
  ASSERT_EQ(g.markers_mm.size(), 4u);
  EXPECT_EQ(g.markers_mm[3], Eigen::Vector3d(0, -25, 135));
  EXPECT_EQ(g.marker_normals.size(), 4u);
  EXPECT_EQ(g.minimum_markers, 3);
  EXPECT_NEAR(g.max_marker_angle_rad, 3.14159265358979323846 / 3, 1e-15);
  EXPECT_EQ(g.max_fit_error_mm, 0.75);  // default
}

TEST(ToolGeometryJson, SameGeometryAsTheRom) {
  const ToolGeometry from_json = ParseToolGeometryJson(kStylus, "stylus.json");
  const ToolGeometry from_rom = LoadRomFile(std::filesystem::path(OSTNAV_SHARED_DIR) /
                                            "data/plus/NdiToolDefinitions/8700340.rom")
                                    .geometry;
  ASSERT_EQ(from_json.markers_mm.size(), from_rom.markers_mm.size());
  for (std::size_t i = 0; i < from_rom.markers_mm.size(); ++i) {
    EXPECT_LT((from_json.markers_mm[i] - from_rom.markers_mm[i]).norm(), 1e-5);
  }
  // And a .rom written out as JSON reads back to the same numbers.
  const ToolGeometry back = ParseToolGeometryJson(ToolGeometryToJson(from_rom), "converted");
  EXPECT_EQ(back.markers_mm, from_rom.markers_mm);
  EXPECT_EQ(back.marker_normals, from_rom.marker_normals);
  EXPECT_EQ(back.minimum_markers, from_rom.minimum_markers);
  EXPECT_EQ(back.part_number, "8700340");
  EXPECT_NEAR(back.max_marker_angle_rad, from_rom.max_marker_angle_rad, 1e-15);
}

std::string ErrorOf(const std::string& text) {
  try {
    ParseToolGeometryJson(text, "tool.json");
  } catch (const ToolDefinitionError& e) {
    return std::string("definition: ") + e.what();
  } catch (const RefusedInput& e) {
    return std::string("refused: ") + e.what();
  }
  return "accepted";
}

TEST(ToolGeometryJson, BadFilesNameTheFieldAndReason) {
  EXPECT_NE(ErrorOf("{").find("definition: tool definition tool.json: not JSON"),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"markers_mm": [[0,0,0],[0,0,50],[0,25,100]]})").find("\"name\": missing"),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"name": "x", "markers_mm": [[0,0,0],[0,0],[0,25,100]]})")
                .find("\"markers_mm\": entry 1 is not [x, y, z]"),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"name": "x", "marker_mm": []})").find("\"marker_mm\": unknown key"),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"name": "x", "markers_mm": [[0,0,0],[0,0,50],[0,25,100]],
                       "minimum_markers": 4})")
                .find("\"minimum_markers\""),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"name": "x", "markers_mm": [[0,0,0],[0,0,50],[0,25,100]],
                       "normals": [[1,0,0]]})")
                .find("1 normals for 3 markers"),
            std::string::npos);
}

TEST(ToolGeometryJson, DegenerateGeometryIsRefused) {
  EXPECT_NE(ErrorOf(R"({"name": "x", "markers_mm": [[0,0,0],[0,0,50]]})").find("refused: "),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"name": "x", "markers_mm": [[0,0,0],[0,0,50],[0,0.5,0]]})")
                .find("markers 1 and 3 are 0.5 mm apart"),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"name": "x", "markers_mm": [[0,0,0],[0,0,50],[0,0.2,105]]})")
                .find("all markers lie on one line"),
            std::string::npos);
  // The middle marker 0.48 mm off the line through the outer two: still collinear (tolerance
  // 0.5 mm); 1.43 mm off it: a usable, if poor, tool.
  EXPECT_NE(ErrorOf(R"({"name": "x", "markers_mm": [[0,0,0],[0,0,50],[0,1,105]]})")
                .find("all markers lie on one line"),
            std::string::npos);
  EXPECT_EQ(ErrorOf(R"({"name": "x", "markers_mm": [[0,0,0],[0,0,50],[0,3,105]]})"), "accepted");
}

}  // namespace
}  // namespace ostnav::ndi
