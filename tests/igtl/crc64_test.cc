// CRC64 (ECMA-182, MSB first, initial 0) against the published check value and against
// libopenigtlink's crc64() on random buffers.
#include "igtl/crc64.h"

#include <gtest/gtest.h>
#include <igtl_util.h>

#include <cstdint>
#include <random>
#include <string_view>
#include <vector>

namespace ostnav::igtl {
namespace {

std::span<const std::uint8_t> Bytes(std::string_view text) {
  return {reinterpret_cast<const std::uint8_t*>(text.data()), text.size()};
}

std::uint64_t LibraryCrc(std::vector<std::uint8_t> data) {
  return crc64(data.data(), data.size(), 0);
}

TEST(Crc64, PublishedCheckValue) {
  // CRC-64/ECMA-182 in the CRC catalogues (Greg Cook's RevEng): check = 0x6C40DF5F0B497347.
  EXPECT_EQ(Crc64(Bytes("123456789")), 0x6C40DF5F0B497347ULL);
}

TEST(Crc64, EmptyInputKeepsTheInitialValue) {
  EXPECT_EQ(Crc64({}), 0u);
  EXPECT_EQ(Crc64({}, 0x1234u), 0x1234u);
}

TEST(Crc64, SingleByteOneIsThePolynomial) {
  // One byte 0x01 shifts a single 1 bit out of the top after 8 steps: the result is the
  // polynomial itself.
  const std::uint8_t one = 1;
  EXPECT_EQ(Crc64({&one, 1}), kCrc64Polynomial);
}

TEST(Crc64, MatchesLibraryOnRandomBuffersOfEveryLengthUpTo300) {
  std::mt19937 rng(20240611);
  std::uniform_int_distribution<int> byte(0, 255);
  for (std::size_t length = 0; length <= 300; ++length) {
    std::vector<std::uint8_t> data(length);
    for (auto& b : data) b = static_cast<std::uint8_t>(byte(rng));
    ASSERT_EQ(Crc64(data), LibraryCrc(data)) << "length " << length;
  }
}

TEST(Crc64, MatchesLibraryOnALargeBuffer) {
  std::mt19937 rng(7);
  std::vector<std::uint8_t> data(1 << 20);
  for (auto& b : data) b = static_cast<std::uint8_t>(rng());
  EXPECT_EQ(Crc64(data), LibraryCrc(data));
}

TEST(Crc64, PiecesContinueLikeTheWhole) {
  std::mt19937 rng(99);
  std::vector<std::uint8_t> data(1000);
  for (auto& b : data) b = static_cast<std::uint8_t>(rng());
  const std::span<const std::uint8_t> all(data);
  for (const std::size_t cut : {0u, 1u, 7u, 8u, 9u, 333u, 999u, 1000u}) {
    EXPECT_EQ(Crc64(all.subspan(cut), Crc64(all.first(cut))), Crc64(all)) << "cut at " << cut;
  }
}

}  // namespace
}  // namespace ostnav::igtl
