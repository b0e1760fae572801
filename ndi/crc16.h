#pragma once
// The CRC-16 of NDI's Combined API: CRC-16/ARC (polynomial 0x8005 processed LSB-first, i.e. the
// reflected constant 0xA001; initial value 0; no final XOR). Check value: "123456789" -> 0xBB3D.
//
// ASCII commands and replies carry it as four uppercase hex digits before the CR, computed over
// every character before it (including ':' and embedded LFs, excluding the CR). Binary replies
// (BX) carry it as a little-endian uint16, once over the 4-byte header and once over the body.
// A property used by some readers: the CRC of data followed by its own CRC (little-endian) is 0.

#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace ostnav::ndi {

std::uint16_t Crc16(std::span<const std::uint8_t> bytes);
std::uint16_t Crc16(std::string_view text);

// Continues a CRC over more bytes: Crc16(a + b) == Crc16Update(Crc16(a), b).
std::uint16_t Crc16Update(std::uint16_t crc, std::span<const std::uint8_t> bytes);

// Four uppercase hex digits, as NDI writes a CRC in ASCII ("A896" for "OKAY").
std::string Crc16Hex(std::uint16_t crc);

}  // namespace ostnav::ndi
