#include "igtl/crc64.h"

#include <array>

namespace ostnav::igtl {
namespace {

// Slicing-by-8: tables[0] is the classic byte-at-a-time table (the CRC of one byte shifted into
// the top of the register); tables[k][b] is tables[0][b] advanced by k more zero bytes, so eight
// input bytes are folded in with eight look-ups instead of eight dependent steps.
using Tables = std::array<std::array<std::uint64_t, 256>, 8>;

constexpr Tables MakeTables() {
  Tables tables{};
  for (std::uint64_t byte = 0; byte < 256; ++byte) {
    std::uint64_t crc = byte << 56;
    for (int bit = 0; bit < 8; ++bit) {
      crc = (crc & (1ULL << 63)) ? (crc << 1) ^ kCrc64Polynomial : crc << 1;
    }
    tables[0][byte] = crc;
  }
  for (int k = 1; k < 8; ++k) {
    for (int byte = 0; byte < 256; ++byte) {
      const std::uint64_t previous = tables[k - 1][byte];
      tables[k][byte] = (previous << 8) ^ tables[0][previous >> 56];
    }
  }
  return tables;
}

constexpr Tables kTables = MakeTables();

}  // namespace

std::uint64_t Crc64(std::span<const std::uint8_t> data, std::uint64_t crc) {
  const std::uint8_t* p = data.data();
  std::size_t n = data.size();
  while (n >= 8) {
    // The register xor the next eight bytes read big-endian; each of its bytes then needs
    // 7, 6, ..., 0 further shifts.
    std::uint64_t word = 0;
    for (int i = 0; i < 8; ++i) word = (word << 8) | p[i];
    word ^= crc;
    crc = kTables[7][word >> 56] ^ kTables[6][(word >> 48) & 0xFF] ^
          kTables[5][(word >> 40) & 0xFF] ^ kTables[4][(word >> 32) & 0xFF] ^
          kTables[3][(word >> 24) & 0xFF] ^ kTables[2][(word >> 16) & 0xFF] ^
          kTables[1][(word >> 8) & 0xFF] ^ kTables[0][word & 0xFF];
    p += 8;
    n -= 8;
  }
  for (; n > 0; --n, ++p) crc = (crc << 8) ^ kTables[0][(crc >> 56) ^ *p];
  return crc;
}

}  // namespace ostnav::igtl
