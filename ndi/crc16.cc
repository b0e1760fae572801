#include "ndi/crc16.h"

#include <array>

namespace ostnav::ndi {
namespace {

// One table entry per byte value: the CRC register after shifting that byte through it.
constexpr std::array<std::uint16_t, 256> MakeTable() {
  std::array<std::uint16_t, 256> table{};
  for (unsigned byte = 0; byte < 256; ++byte) {
    std::uint16_t crc = static_cast<std::uint16_t>(byte);
    for (int bit = 0; bit < 8; ++bit) {
      crc = (crc & 1u) ? static_cast<std::uint16_t>((crc >> 1) ^ 0xA001u)
                       : static_cast<std::uint16_t>(crc >> 1);
    }
    table[byte] = crc;
  }
  return table;
}

constexpr std::array<std::uint16_t, 256> kTable = MakeTable();

}  // namespace

std::uint16_t Crc16Update(std::uint16_t crc, std::span<const std::uint8_t> bytes) {
  for (const std::uint8_t byte : bytes) {
    crc = static_cast<std::uint16_t>((crc >> 8) ^ kTable[(crc ^ byte) & 0xFFu]);
  }
  return crc;
}

std::uint16_t Crc16(std::span<const std::uint8_t> bytes) {
  return Crc16Update(0, bytes);
}

std::uint16_t Crc16(std::string_view text) {
  return Crc16(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(text.data()),
                                             text.size()));
}

std::string Crc16Hex(std::uint16_t crc) {
  static constexpr char kDigits[] = "0123456789ABCDEF";
  std::string hex(4, '0');
  for (int i = 3; i >= 0; --i) {
    hex[static_cast<std::size_t>(i)] = kDigits[crc & 0xFu];
    crc = static_cast<std::uint16_t>(crc >> 4);
  }
  return hex;
}

}  // namespace ostnav::ndi
