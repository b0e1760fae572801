// The .rom writer: images it builds read back through ParseRom (checksum verified) to the same
// markers and identity, for a JSON geometry and for the real 8700340.rom's geometry; geometry a
// .rom cannot hold is refused with the tool named.
#include "ndi/rom_writer.h"

#include "ndi/rom_file.h"
#include "ndi/tool_geometry_json.h"

#include <gtest/gtest.h>

#include <filesystem>

namespace ostnav::ndi {
namespace {

// float32 storage of values up to ~150 mm: well under 1e-5 mm of rounding.
constexpr double kMarkerToleranceMm = 1e-5;

void ExpectSameGeometry(const ToolGeometry& expected, const ToolGeometry& actual) {
  ASSERT_EQ(actual.markers_mm.size(), expected.markers_mm.size());
  for (std::size_t i = 0; i < expected.markers_mm.size(); ++i) {
    EXPECT_LT((actual.markers_mm[i] - expected.markers_mm[i]).norm(), kMarkerToleranceMm) << i;
    EXPECT_LT((actual.marker_normals[i] - expected.marker_normals[i]).norm(), 1e-6) << i;
  }
  EXPECT_EQ(actual.minimum_markers, expected.minimum_markers);
  EXPECT_NEAR(actual.max_fit_error_mm, expected.max_fit_error_mm, 1e-6);
  EXPECT_NEAR(actual.max_marker_angle_rad, expected.max_marker_angle_rad, 1e-9);
  EXPECT_EQ(actual.part_number, expected.part_number);
  EXPECT_EQ(actual.manufacturer, expected.manufacturer);
  EXPECT_EQ(actual.main_type, expected.main_type);
  EXPECT_EQ(actual.subtype, expected.subtype);
  EXPECT_EQ(actual.revision, expected.revision);
  EXPECT_EQ(actual.serial_number, expected.serial_number);
}

TEST(RomWriter, JsonGeometryRoundTripsThroughParseRom) {
  const ToolGeometry json = ParseToolGeometryJson(R"({
    "name": "Pointer",
    "part_number": "OST-PTR-01",
    "markers_mm": [[0, 0, 0], [0, 0, 50.125], [0, 25, 100], [0, -25, 135], [12.5, 3, 70]],
    "normals": [[1, 0, 0], [1, 0, 0], [1, 0, 0], [1, 0, 0], [0, 1, 0]],
    "minimum_markers": 3,
    "max_fit_error_mm": 0.5,
    "max_marker_angle_deg": 80
  })",
                                                  "pointer.json");
  const std::vector<std::uint8_t> image = BuildRom(json);
  ASSERT_EQ(image.size(), kRomSize);
  const RomFile rom = ParseRom(image, "built pointer.rom");  // throws on a bad checksum
  ExpectSameGeometry(json, rom.geometry);
  EXPECT_EQ(rom.geometry.marker_type, 41);  // passive sphere, 880 nm: JSON leaves it unset
  EXPECT_EQ(rom.geometry.name, "OST-PTR-01");
}

TEST(RomWriter, RealRomGeometryRoundTrips) {
  const std::filesystem::path path =
      std::filesystem::path(OSTNAV_SHARED_DIR) / "data/plus/NdiToolDefinitions/8700340.rom";
  const RomFile original = LoadRomFile(path);
  const std::vector<std::uint8_t> image = BuildRom(original.geometry);
  const std::uint16_t stored = static_cast<std::uint16_t>(image[4] | (image[5] << 8));
  EXPECT_EQ(stored, RomChecksum(image));
  const RomFile rebuilt = ParseRom(image, "rebuilt 8700340.rom");
  ExpectSameGeometry(original.geometry, rebuilt.geometry);
  EXPECT_EQ(rebuilt.geometry.marker_type, original.geometry.marker_type);
  EXPECT_EQ(rebuilt.geometry.main_type, 2);  // a probe
  // The fields the geometry carries sit where NDI put them: the same bytes at those offsets.
  for (const std::size_t at : {std::size_t{8}, std::size_t{15}, std::size_t{24}, std::size_t{28},
                               std::size_t{32}, std::size_t{655}}) {
    EXPECT_EQ(image[at], original.bytes[at]) << "offset " << at;
  }
}

ToolGeometry Triangle() {
  ToolGeometry g;
  g.name = "Triangle";
  g.markers_mm = {{0, 0, 0}, {50, 0, 0}, {0, 40, 0}};
  g.marker_normals.assign(3, Eigen::Vector3d::UnitZ());
  return g;
}

void ExpectRefused(const ToolGeometry& g, const std::string& reason_part) {
  try {
    (void)BuildRom(g);
    FAIL() << "expected a refusal mentioning: " << reason_part;
  } catch (const ToolDefinitionError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(g.name), std::string::npos) << what;
    EXPECT_NE(what.find(reason_part), std::string::npos) << what;
  }
}

TEST(RomWriter, RefusesMoreThanTwentyMarkers) {
  ToolGeometry g = Triangle();
  g.markers_mm.clear();
  for (int i = 0; i < 21; ++i) g.markers_mm.emplace_back(10.0 * i, (i % 3) * 7.0, 0);
  g.marker_normals.assign(21, Eigen::Vector3d::UnitZ());
  ExpectRefused(g, "21 markers");
  g.markers_mm.pop_back();
  g.marker_normals.pop_back();
  EXPECT_EQ(ParseRom(BuildRom(g), "20 markers").geometry.markers_mm.size(), 20u);
}

TEST(RomWriter, RefusesFewerThanThreeMarkers) {
  ToolGeometry g = Triangle();
  g.markers_mm.pop_back();
  g.marker_normals.pop_back();
  ExpectRefused(g, "2 markers");
}

TEST(RomWriter, RefusesWhatTheFieldsCannotHold) {
  ToolGeometry g = Triangle();
  g.part_number = "123456789012345678901";  // 21 characters
  ExpectRefused(g, "part number");
  g = Triangle();
  g.minimum_markers = 4;
  ExpectRefused(g, "minimum marker count 4");
  g = Triangle();
  g.markers_mm[1].x() = std::nan("");
  ExpectRefused(g, "marker 2");
}

}  // namespace
}  // namespace ostnav::ndi
