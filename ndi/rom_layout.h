#pragma once
// Where each field lives in a 752-byte NDI .rom tool definition (all little-endian;
// ../shared/ref/ndi-combined-api.md section 8). One table for the reader (rom_file.cc) and the
// writer (rom_writer.cc), so the two can never disagree.

#include <cstddef>

namespace ostnav::ndi::rom_layout {

inline constexpr std::size_t kChecksumOffset = 4;  // uint16: sum of bytes kChecksumStart..751
inline constexpr std::size_t kChecksumStart = 6;
inline constexpr std::size_t kAlwaysOneOffset = 8;
inline constexpr std::size_t kSubtypeOffset = 12;
inline constexpr std::size_t kMainTypeOffset = 15;
inline constexpr std::size_t kRevisionOffset = 16;
inline constexpr std::size_t kSerialOffset = 20;
inline constexpr std::size_t kMaxAngleOffset = 24;
inline constexpr std::size_t kMarkerCountOffset = 28;
inline constexpr std::size_t kMinimumMarkersOffset = 32;
inline constexpr std::size_t kMaxErrorOffset = 36;
inline constexpr std::size_t kUnknownFloatOffset = 64;  // 10.0 in NDI's files
inline constexpr std::size_t kPositionsOffset = 72;
inline constexpr std::size_t kNormalsOffset = 312;
inline constexpr std::size_t kLedsOffset = 572;  // tracking LED and LEDs 1-3
inline constexpr std::size_t kPortDiodeOffset = 576;
inline constexpr std::size_t kManufacturerOffset = 580;
inline constexpr std::size_t kManufacturerLength = 12;
inline constexpr std::size_t kPartNumberOffset = 592;
inline constexpr std::size_t kPartNumberLength = 20;
inline constexpr std::size_t kUnknownByteOffset = 612;  // 9 in NDI's files
inline constexpr std::size_t kFaceNumbersOffset = 613;
inline constexpr std::size_t kGroupNumbersOffset = 633;
inline constexpr std::size_t kMarkerTypeOffset = 655;
inline constexpr std::size_t kMaxMarkers = 20;

}  // namespace ostnav::ndi::rom_layout
