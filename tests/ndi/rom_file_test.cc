// The real .rom files in shared/data/plus/NdiToolDefinitions: checksums verified, identity and
// marker geometry as decoded in shared/ref/ndi-combined-api.md §8; corrupt files rejected with
// the file named; the PVWR upload chunks.
#include "ndi/rom_file.h"

#include "core/atomic_file.h"
#include "ndi/command.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace ostnav::ndi {
namespace {

std::filesystem::path RomPath(const std::string& part) {
  return std::filesystem::path(OSTNAV_SHARED_DIR) / "data/plus/NdiToolDefinitions" /
         (part + ".rom");
}

std::vector<std::uint8_t> ReadBytes(const std::filesystem::path& path) {
  const std::string s = ReadFile(path);
  return {s.begin(), s.end()};
}

struct Expected {
  std::string part;
  std::uint8_t main_type;
  int minimum;
  double max_error_mm;
  std::vector<Eigen::Vector3d> markers;
};

// Marker positions as the fact sheet decodes them (8700339, 8700340, 8700449) and as these
// files hold them (8700248, 8700302: read here, float32 values that are whole or 2-decimal mm).
const std::vector<Expected> kRoms = {
    {"8700339", 1, 4, 0.75, {{0, 0, 0}, {0, 28.59, 41.02}, {0, 0, 88}, {0, -44.32, 40.45}}},
    {"8700340", 2, 4, 0.75, {{0, 0, 0}, {0, 0, 50}, {0, 25, 100}, {0, -25, 135}}},
    {"8700449", 1, 4, 0.75, {{0, 0, 0}, {0, 47.38, 28.99}, {0, 0, 89.1}, {0, -35.36, 35.36}}},
    {"8700248", 2, 3, 1.5, {{0, 0, 0}, {0, 0, 50}, {0, 0, 105}}},
    {"8700302", 1, 3, 2.0, {{-113, -65, 7.42}, {-113, 43, 7.42}, {-13, 65, 7.42}, {0, -65, 7.42}}},
};

TEST(RomFile, EveryRealFileParsesWithItsChecksumVerified) {
  for (const Expected& e : kRoms) {
    SCOPED_TRACE(e.part);
    const std::vector<std::uint8_t> bytes = ReadBytes(RomPath(e.part));
    ASSERT_EQ(bytes.size(), kRomSize);
    EXPECT_EQ(RomChecksum(bytes), bytes[4] | (bytes[5] << 8));
    const RomFile rom = LoadRomFile(RomPath(e.part));
    const ToolGeometry& g = rom.geometry;
    EXPECT_EQ(g.part_number, e.part);
    EXPECT_EQ(g.name, e.part);
    EXPECT_EQ(g.manufacturer, "NDI");
    EXPECT_EQ(g.main_type, e.main_type);
    EXPECT_EQ(g.minimum_markers, e.minimum);
    EXPECT_FLOAT_EQ(g.max_fit_error_mm, e.max_error_mm);
    EXPECT_EQ(g.marker_type, 0x29);  // passive sphere, 880 nm
    ASSERT_EQ(g.markers_mm.size(), e.markers.size());
    for (std::size_t i = 0; i < e.markers.size(); ++i) {
      // float32 of a 2-decimal mm value: within 1e-5 mm.
      EXPECT_LT((g.markers_mm[i] - e.markers[i]).norm(), 1e-5) << "marker " << i + 1;
    }
    EXPECT_EQ(rom.bytes, bytes);
  }
}

TEST(RomFile, ReferenceIdentityMatchesSawNdiTrackersUniqueId) {
  // sawNDITracker names this tool 01-34801403-8700339: main type, serial, part number.
  const RomFile rom = LoadRomFile(RomPath("8700339"));
  EXPECT_EQ(rom.geometry.serial_number, 0x34801403u);
  EXPECT_NEAR(rom.geometry.max_marker_angle_rad, 3.14159265358979 / 2, 1e-12);
}

TEST(RomFile, StylusInterMarkerDistances) {
  // 8700340's four markers: (0,0,0), (0,0,50), (0,25,100), (0,-25,135).
  const ToolGeometry g = LoadRomFile(RomPath("8700340")).geometry;
  EXPECT_NEAR(MarkerDistanceMm(g, 0, 1), 50.0, 1e-5);
  EXPECT_NEAR(MarkerDistanceMm(g, 0, 2), std::sqrt(25.0 * 25 + 100 * 100), 1e-5);  // 103.08
  EXPECT_NEAR(MarkerDistanceMm(g, 0, 3), std::sqrt(25.0 * 25 + 135 * 135), 1e-5);  // 137.30
  EXPECT_NEAR(MarkerDistanceMm(g, 1, 2), std::sqrt(25.0 * 25 + 50 * 50), 1e-5);    // 55.90
  EXPECT_NEAR(MarkerDistanceMm(g, 1, 3), std::sqrt(25.0 * 25 + 85 * 85), 1e-5);    // 88.60
  EXPECT_NEAR(MarkerDistanceMm(g, 2, 3), std::sqrt(50.0 * 50 + 35 * 35), 1e-5);    // 61.03
  for (const Eigen::Vector3d& n : g.marker_normals) EXPECT_EQ(n, Eigen::Vector3d(1, 0, 0));
}

TEST(RomFile, FlippedByteFailsTheChecksumNamingTheFile) {
  std::vector<std::uint8_t> bytes = ReadBytes(RomPath("8700340"));
  bytes[100] ^= 0x01;  // inside marker 3's position
  const std::filesystem::path path =
      std::filesystem::path(OSTNAV_BINARY_DIR) / "ndi_test_corrupt_8700340.rom";
  {
    std::ofstream out(path, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
  }
  try {
    LoadRomFile(path);
    FAIL() << "a corrupted .rom was accepted";
  } catch (const ToolDefinitionError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(path.string()), std::string::npos) << message;
    EXPECT_NE(message.find("checksum mismatch"), std::string::npos) << message;
  }
  std::filesystem::remove(path);
}

TEST(RomFile, OtherDefectsAreNamed) {
  const std::vector<std::uint8_t> good = ReadBytes(RomPath("8700339"));
  auto message_of = [](std::span<const std::uint8_t> image) -> std::string {
    try {
      ParseRom(image, "test.rom");
    } catch (const ToolDefinitionError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(message_of(std::span(good).first(700)).find("700 bytes"), std::string::npos);
  std::vector<std::uint8_t> not_ndi = good;
  not_ndi[0] = 'X';
  EXPECT_NE(message_of(not_ndi).find("NDI"), std::string::npos);
  // A marker count of 2 with the checksum fixed up: the count is refused, not the checksum.
  std::vector<std::uint8_t> two = good;
  two[28] = 2;
  const std::uint16_t sum = RomChecksum(two);
  two[4] = sum & 0xFF;
  two[5] = sum >> 8;
  EXPECT_NE(message_of(two).find("marker count 2"), std::string::npos) << message_of(two);
  EXPECT_THROW(LoadRomFile("/nonexistent/x.rom"), ToolDefinitionError);
  // A PVWR image padded to 1024 bytes parses the same.
  std::vector<std::uint8_t> padded = good;
  padded.resize(1024, 0);
  EXPECT_EQ(ParseRom(padded, "padded").geometry.markers_mm.size(), 4u);
}

TEST(Pvwr, ChunksHexAndCommands) {
  const std::vector<std::uint8_t> bytes = ReadBytes(RomPath("8700339"));
  const std::vector<PvwrChunk> chunks = PvwrChunks(bytes);
  ASSERT_EQ(chunks.size(), 12u);  // 752 bytes: 11 full chunks and 48 bytes
  EXPECT_EQ(chunks[11].address, 0x02C0);
  EXPECT_EQ(chunks[11].bytes[47], bytes[751]);
  EXPECT_EQ(chunks[11].bytes[48], 0);  // zero padding
  const std::string parameters = PvwrParameters(0x0A, chunks[0]);
  ASSERT_EQ(parameters.size(), 6u + 128);
  // The guide's PVWR example begins "PVWR 020000" then 4E444900 ("NDI\0").
  EXPECT_EQ(PvwrParameters(0x02, chunks[0]).substr(0, 14), "0200004E444900");

  const std::vector<std::string> commands = PvwrCommands(0x0A, bytes);
  ASSERT_EQ(commands.size(), 12u);
  EXPECT_EQ(commands[1].substr(0, 11), "PVWR:0A0040");
  // What the device receives reassembles into the same image.
  std::vector<std::uint8_t> image(kPvwrMaxImageSize, 0xEE);
  for (const std::string& line : commands) {
    const Result<Command> command = ParseCommand(line);
    ASSERT_TRUE(command) << command.error().message;
    ASSERT_EQ(command->name, "PVWR");
    const Result<PvwrWrite> write = ParsePvwrParameters(command->parameters);
    ASSERT_TRUE(write) << write.error().message;
    EXPECT_EQ(write->handle, 0x0A);
    std::copy(write->chunk.bytes.begin(), write->chunk.bytes.end(),
              image.begin() + write->chunk.address);
  }
  EXPECT_TRUE(std::equal(bytes.begin(), bytes.end(), image.begin()));
  EXPECT_EQ(ParseRom(image, "upload").geometry.part_number, "8700339");
}

TEST(Pvwr, DeviceRejectsBadParameters) {
  EXPECT_EQ(ParsePvwrParameters("0A0000").error().kind, DecodeError::Kind::kMalformed);
  std::string bad_address = "0A0010" + std::string(128, '0');
  EXPECT_FALSE(ParsePvwrParameters(bad_address));
  std::string high_address = "0A0400" + std::string(128, '0');
  EXPECT_FALSE(ParsePvwrParameters(high_address));
  std::string bad_digit = "0A0000" + std::string(127, '0') + "G";
  EXPECT_FALSE(ParsePvwrParameters(bad_digit));
  EXPECT_THROW(PvwrChunks(std::vector<std::uint8_t>(1025, 0)), ToolDefinitionError);
}

}  // namespace
}  // namespace ostnav::ndi
