// CRC-16 against every known-good vector in shared/ref/ndi-combined-api.md §1.2.
#include "ndi/crc16.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

namespace ostnav::ndi {
namespace {

struct Vector {
  const char* text;
  std::uint16_t crc;
};

// The fact sheet's table: text CRC'd, then the CRC the device (or the guide) pairs it with.
constexpr Vector kVectors[] = {
    {"INIT:", 0xE3A5},
    {"OKAY", 0xA896},
    {"RESET", 0xBE6F},
    {"VER:0", 0x65EE},
    {"GETINFO:Features.Firmware.Version", 0x0492},
    {"G.001.004", 0xA0C0},
    {"1", 0xD4C1},
    {"00", 0x1414},
    {"0101031", 0xF1AF},
    {"04", 0xD715},
    {"012", 0x4A94},
    {"3", 0x1540},
    {"0000003F", 0xEEEC},
    {"ERROR0C", 0x4E42},
    {"123456789", 0xBB3D},
    {"TX:0801", 0xC19B},
    {"SCUONLY", 0xC3E3},
};

TEST(Crc16, MatchesEveryPublishedVector) {
  for (const Vector& v : kVectors) {
    EXPECT_EQ(Crc16(std::string(v.text)), v.crc) << v.text;
  }
}

TEST(Crc16, HexIsFourUppercaseDigits) {
  EXPECT_EQ(Crc16Hex(0xE3A5), "E3A5");
  EXPECT_EQ(Crc16Hex(0x0492), "0492");
  EXPECT_EQ(Crc16Hex(0x0000), "0000");
}

TEST(Crc16, EmptyIsZero) {
  EXPECT_EQ(Crc16(std::string_view()), 0);
}

TEST(Crc16, UpdateContinuesACrc) {
  const std::string a = "GETINFO:", b = "Features.Firmware.Version";
  const auto* bytes = reinterpret_cast<const std::uint8_t*>(b.data());
  EXPECT_EQ(Crc16Update(Crc16(a), std::span<const std::uint8_t>(bytes, b.size())), 0x0492);
}

TEST(Crc16, DataFollowedByItsLittleEndianCrcGivesZero) {
  // The property ndicapi relies on for binary replies: the BX example's header.
  std::vector<std::uint8_t> header = {0xC4, 0xA5, 0x57, 0x00};
  const std::uint16_t crc = Crc16(header);
  EXPECT_EQ(crc, 0x2313);
  header.push_back(static_cast<std::uint8_t>(crc & 0xFF));
  header.push_back(static_cast<std::uint8_t>(crc >> 8));
  EXPECT_EQ(Crc16(header), 0);
}

}  // namespace
}  // namespace ostnav::ndi
