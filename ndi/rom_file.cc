#include "ndi/rom_file.h"

#include "ndi/rom_layout.h"

#include "core/atomic_file.h"
#include "ndi/port_handle_replies.h"
#include "ndi/text_fields.h"

#include <algorithm>
#include <bit>
#include <cmath>

namespace ostnav::ndi {
namespace {

using namespace rom_layout;  // the field offsets (ndi/rom_layout.h)

std::uint16_t U16(std::span<const std::uint8_t> b, std::size_t at) {
  return static_cast<std::uint16_t>(b[at] | (b[at + 1] << 8));
}
std::uint32_t U32(std::span<const std::uint8_t> b, std::size_t at) {
  return static_cast<std::uint32_t>(b[at]) | (static_cast<std::uint32_t>(b[at + 1]) << 8) |
         (static_cast<std::uint32_t>(b[at + 2]) << 16) |
         (static_cast<std::uint32_t>(b[at + 3]) << 24);
}
double F32(std::span<const std::uint8_t> b, std::size_t at) {
  return static_cast<double>(std::bit_cast<float>(U32(b, at)));
}
Eigen::Vector3d Vec3(std::span<const std::uint8_t> b, std::size_t at) {
  return {F32(b, at), F32(b, at + 4), F32(b, at + 8)};
}
std::string Ascii(std::span<const std::uint8_t> b, std::size_t at, std::size_t length) {
  std::string text(reinterpret_cast<const char*>(b.data() + at), length);
  return TrimTrailing(text.substr(0, text.find('\0')));
}

[[noreturn]] void Fail(std::string_view source, const std::string& reason) {
  throw ToolDefinitionError("tool definition " + std::string(source) + ": " + reason);
}

}  // namespace

std::uint16_t RomChecksum(std::span<const std::uint8_t> image) {
  std::uint32_t sum = 0;
  for (std::size_t i = kChecksumStart; i < kRomSize && i < image.size(); ++i) sum += image[i];
  return static_cast<std::uint16_t>(sum & 0xFFFFu);
}

RomFile ParseRom(std::span<const std::uint8_t> image, std::string_view source) {
  if (image.size() < kRomSize) {
    Fail(source, std::to_string(image.size()) + " bytes, a .rom has " + std::to_string(kRomSize));
  }
  if (image[0] != 'N' || image[1] != 'D' || image[2] != 'I') {
    Fail(source, "does not start with \"NDI\" (not a .rom file)");
  }
  const std::uint16_t stored = U16(image, kChecksumOffset);
  const std::uint16_t computed = RomChecksum(image);
  if (stored != computed) {
    std::string stored_hex, computed_hex;
    detail::AppendHex(stored_hex, stored, 4);
    detail::AppendHex(computed_hex, computed, 4);
    Fail(source, "checksum mismatch: stored 0x" + stored_hex + ", bytes 6-751 sum to 0x" +
                     computed_hex + " (corrupt file)");
  }
  ToolGeometry geometry;
  const int count = image[kMarkerCountOffset];
  if (count < 3 || count > static_cast<int>(kMaxMarkers)) {
    Fail(source, "marker count " + std::to_string(count) + " is outside 3-20");
  }
  geometry.minimum_markers = image[kMinimumMarkersOffset];
  if (geometry.minimum_markers < 1 || geometry.minimum_markers > count) {
    Fail(source, "minimum marker count " + std::to_string(geometry.minimum_markers) +
                     " is outside 1-" + std::to_string(count));
  }
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector3d position = Vec3(image, kPositionsOffset + 12 * static_cast<size_t>(i));
    const Eigen::Vector3d normal = Vec3(image, kNormalsOffset + 12 * static_cast<size_t>(i));
    if (!position.allFinite() || !normal.allFinite()) {
      Fail(source, "marker " + std::to_string(i + 1) + " has a non-finite position or normal");
    }
    geometry.markers_mm.push_back(position);
    geometry.marker_normals.push_back(normal);
  }
  geometry.max_fit_error_mm = F32(image, kMaxErrorOffset);
  if (!std::isfinite(geometry.max_fit_error_mm) || geometry.max_fit_error_mm < 0) {
    Fail(source, "maximum 3D error is not a non-negative number");
  }
  geometry.max_marker_angle_rad = image[kMaxAngleOffset] * 3.14159265358979323846 / 180.0;
  geometry.subtype = image[kSubtypeOffset];
  geometry.main_type = image[kMainTypeOffset];
  geometry.revision = U16(image, kRevisionOffset);
  geometry.serial_number = U32(image, kSerialOffset);
  geometry.marker_type = image[kMarkerTypeOffset];
  geometry.manufacturer = Ascii(image, kManufacturerOffset, kManufacturerLength);
  geometry.part_number = Ascii(image, kPartNumberOffset, kPartNumberLength);
  geometry.name = geometry.part_number.empty() ? std::string(source) : geometry.part_number;

  RomFile rom;
  rom.geometry = std::move(geometry);
  rom.bytes.assign(image.begin(), image.end());
  return rom;
}

RomFile LoadRomFile(const std::filesystem::path& path) {
  std::string contents;
  try {
    contents = ReadFile(path);
  } catch (const std::exception& e) {
    throw ToolDefinitionError("tool definition " + path.string() + ": " + e.what());
  }
  return ParseRom(std::span<const std::uint8_t>(
                      reinterpret_cast<const std::uint8_t*>(contents.data()), contents.size()),
                  path.string());
}

std::vector<PvwrChunk> PvwrChunks(std::span<const std::uint8_t> image) {
  if (image.empty()) throw ToolDefinitionError("PVWR: empty tool definition image");
  if (image.size() > kPvwrMaxImageSize) {
    throw ToolDefinitionError("PVWR: image of " + std::to_string(image.size()) +
                              " bytes, at most 1024 fit in 16 chunks");
  }
  std::vector<PvwrChunk> chunks((image.size() + kPvwrChunkSize - 1) / kPvwrChunkSize);
  for (std::size_t c = 0; c < chunks.size(); ++c) {
    chunks[c].address = static_cast<std::uint16_t>(c * kPvwrChunkSize);
    const std::size_t start = c * kPvwrChunkSize;
    const std::size_t length = std::min(kPvwrChunkSize, image.size() - start);
    std::copy_n(image.begin() + static_cast<std::ptrdiff_t>(start), length,
                chunks[c].bytes.begin());
  }
  return chunks;
}

std::string PvwrParameters(std::uint8_t handle, const PvwrChunk& chunk) {
  std::string parameters;
  parameters.reserve(6 + 2 * kPvwrChunkSize);
  detail::AppendHex(parameters, handle, 2);
  detail::AppendHex(parameters, chunk.address, 4);
  for (const std::uint8_t byte : chunk.bytes) detail::AppendHex(parameters, byte, 2);
  return parameters;
}

std::vector<std::string> PvwrCommands(std::uint8_t handle, std::span<const std::uint8_t> image,
                                      CommandForm form) {
  std::vector<std::string> commands;
  for (const PvwrChunk& chunk : PvwrChunks(image)) {
    commands.push_back(FormatCommand("PVWR", PvwrParameters(handle, chunk), form));
  }
  return commands;
}

Result<PvwrWrite> ParsePvwrParameters(std::string_view parameters) {
  constexpr std::size_t kLength = 6 + 2 * kPvwrChunkSize;
  if (parameters.size() != kLength) {
    return Malformed("PVWR: " + std::to_string(parameters.size()) + " parameter characters, " +
                     std::to_string(kLength) + " expected (handle, address, 128 hex digits)");
  }
  detail::TextCursor cursor(parameters, "PVWR parameters");
  PvwrWrite write;
  const Result<std::uint64_t> handle = cursor.Hex(2);
  if (!handle) return handle.error();
  const Result<std::uint64_t> address = cursor.Hex(4);
  if (!address) return address.error();
  if (address.value() % kPvwrChunkSize != 0 || address.value() > 0x03C0) {
    return Malformed("PVWR: address " + std::to_string(address.value()) +
                     " is not a multiple of 64 in 0x0000-0x03C0");
  }
  write.handle = static_cast<std::uint8_t>(handle.value());
  write.chunk.address = static_cast<std::uint16_t>(address.value());
  for (std::uint8_t& byte : write.chunk.bytes) {
    const Result<std::uint64_t> value = cursor.Hex(2);
    if (!value) return value.error();
    byte = static_cast<std::uint8_t>(value.value());
  }
  return write;
}

}  // namespace ostnav::ndi
