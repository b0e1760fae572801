#pragma once
// The CRC64 that OpenIGTLink puts in every header: ECMA-182 polynomial 0x42F0E1EBA9EA3693,
// processed most significant bit first, starting at 0, no final xor (the "CRC-64/ECMA-182"
// of the CRC catalogues; its check value for the ASCII bytes "123456789" is 0x6C40DF5F0B497347).
// It covers the message body only, never the header.

#include <cstdint>
#include <span>

namespace ostnav::igtl {

inline constexpr std::uint64_t kCrc64Polynomial = 0x42F0E1EBA9EA3693ULL;

// The CRC of `data`, continuing from `crc` (pass a previous result to checksum a buffer in
// pieces: Crc64(b, Crc64(a)) == Crc64(a followed by b)).
std::uint64_t Crc64(std::span<const std::uint8_t> data, std::uint64_t crc = 0);

}  // namespace ostnav::igtl
