#pragma once
// NDI .rom tool definition files (the binary that 6D Architect writes and PVWR uploads).
//
// No public specification exists; the layout follows the two reverse-engineered descriptions in
// shared/ref/ndi-combined-api.md §8 (752 bytes, little-endian): "NDI" at 0, a uint16 checksum at
// 4 that is the 16-bit sum of bytes 6-751, main type at 15, marker count at 28, minimum markers
// at 32, maximum 3D error (float32 mm) at 36, 20 marker positions (3 x float32 mm) from 72,
// 20 normals from 312, manufacturer (12 ASCII) at 580, part number (20 ASCII) at 592, marker
// type at 655.
//
// Upload: PVWR writes 64 bytes at a time, as 128 hex digits, at addresses 0x0000-0x03C0.

#include "ndi/command.h"
#include "ndi/decode_error.h"
#include "ndi/tool_geometry.h"

#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace ostnav::ndi {

inline constexpr std::size_t kRomSize = 752;
inline constexpr std::size_t kPvwrChunkSize = 64;
inline constexpr std::size_t kPvwrMaxImageSize = 1024;  // 16 chunks

struct RomFile {
  ToolGeometry geometry;
  std::vector<std::uint8_t> bytes;  // the image as read (what PVWR sends)
};

// The checksum a .rom stores at bytes 4-5: the 16-bit sum of bytes 6-751. Needs kRomSize bytes.
std::uint16_t RomChecksum(std::span<const std::uint8_t> image);

// Parses a .rom image of at least kRomSize bytes (a PVWR upload may be padded to 1024; bytes
// past 752 are ignored). `source` names it in errors ("8700340.rom", "PVWR image of handle 0A").
// Throws ToolDefinitionError naming the source and the reason: too short, no "NDI" signature,
// checksum mismatch (stored and computed values), marker count outside 3-20, minimum marker
// count outside 1..count, a non-finite number.
RomFile ParseRom(std::span<const std::uint8_t> image, std::string_view source);
// Reads and parses a file; errors name the path.
RomFile LoadRomFile(const std::filesystem::path& path);

struct PvwrChunk {
  std::uint16_t address = 0;  // byte offset in the image: 0x0000, 0x0040, ... 0x03C0
  std::array<std::uint8_t, kPvwrChunkSize> bytes{};
};

// The image in 64-byte chunks, as many as it needs (752 bytes -> 12), the last zero-padded.
// Throws ToolDefinitionError for an empty image or one over 1024 bytes.
std::vector<PvwrChunk> PvwrChunks(std::span<const std::uint8_t> image);

// "0A0000" + 128 uppercase hex digits: the parameters of PVWR for `handle`.
std::string PvwrParameters(std::uint8_t handle, const PvwrChunk& chunk);
// The whole upload as command lines: "PVWR:0A0000<128 hex><CRC>\r", ...
std::vector<std::string> PvwrCommands(std::uint8_t handle, std::span<const std::uint8_t> image,
                                      CommandForm form = CommandForm::kWithCrc);

// Device side: the parameters of a received PVWR (handle, address, 128 hex digits, either case).
// kMalformed for a wrong length, a bad hex digit, or an address that is not a multiple of 64 or
// is above 0x03C0.
struct PvwrWrite {
  std::uint8_t handle = 0;
  PvwrChunk chunk;
};
Result<PvwrWrite> ParsePvwrParameters(std::string_view parameters);

}  // namespace ostnav::ndi
