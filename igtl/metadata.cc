#include "igtl/metadata.h"

#include "igtl/byte_io.h"

#include <algorithm>
#include <limits>

namespace ostnav::igtl {
namespace {

constexpr std::size_t kEntryHeaderSize = 8;  // KEY_SIZE u16, VALUE_ENCODING u16, VALUE_SIZE u32

std::string EntryProblem(std::string_view key, std::string_view value, std::uint16_t encoding) {
  if (key.empty()) return "a metadata key is empty";
  if (key.size() > std::numeric_limits<std::uint16_t>::max()) {
    return "metadata key of " + std::to_string(key.size()) + " bytes is over 65535";
  }
  if (const std::string problem = TextEncodingProblem(kEncodingUsAscii, key); !problem.empty()) {
    return "metadata key '" + std::string(key) + "': " + problem;
  }
  if (value.size() > std::numeric_limits<std::uint32_t>::max()) {
    return "metadata value of '" + std::string(key) + "' is over 4 GiB";
  }
  if (const std::string problem = TextEncodingProblem(encoding, value); !problem.empty()) {
    return "metadata value of '" + std::string(key) + "' (encoding " + std::to_string(encoding) +
           "): " + problem;
  }
  return {};
}

}  // namespace

void Metadata::Set(std::string_view key, std::string_view value, std::uint16_t encoding) {
  if (const std::string problem = EntryProblem(key, value, encoding); !problem.empty()) {
    throw ProtocolError(problem);
  }
  for (MetadataEntry& entry : entries_) {
    if (entry.key == key) {
      entry.value = value;
      entry.encoding = encoding;
      return;
    }
  }
  if (entries_.size() == std::numeric_limits<std::uint16_t>::max()) {
    throw ProtocolError("more than 65535 metadata entries");
  }
  entries_.push_back({std::string(key), std::string(value), encoding});
}

const MetadataEntry* Metadata::Find(std::string_view key) const {
  for (const MetadataEntry& entry : entries_) {
    if (entry.key == key) return &entry;
  }
  return nullptr;
}

std::size_t MetadataHeaderSize(const Metadata& metadata) {
  return 2 + kEntryHeaderSize * metadata.size();
}

std::size_t MetadataDataSize(const Metadata& metadata) {
  std::size_t size = 0;
  for (const MetadataEntry& entry : metadata.entries())
    size += entry.key.size() + entry.value.size();
  return size;
}

void AppendMetadata(const Metadata& metadata, std::vector<std::uint8_t>& out) {
  ByteWriter w(out);
  w.U16(static_cast<std::uint16_t>(metadata.size()));
  for (const MetadataEntry& entry : metadata.entries()) {
    w.U16(static_cast<std::uint16_t>(entry.key.size()));
    w.U16(entry.encoding);
    w.U32(static_cast<std::uint32_t>(entry.value.size()));
  }
  for (const MetadataEntry& entry : metadata.entries()) {
    w.Bytes(entry.key);
    w.Bytes(entry.value);
  }
}

Metadata DecodeMetadata(std::span<const std::uint8_t> header_bytes,
                        std::span<const std::uint8_t> data_bytes, std::string_view what) {
  const std::string prefix = std::string(what) + ": ";
  if (header_bytes.empty()) {
    if (!data_bytes.empty()) {
      throw ProtocolError(prefix + std::to_string(data_bytes.size()) +
                          " bytes of metadata but no metadata header");
    }
    return {};
  }
  ByteReader header(header_bytes, what);
  const std::uint16_t count = header.U16("metadata COUNT");
  if (header_bytes.size() != 2 + kEntryHeaderSize * count) {
    throw ProtocolError(prefix + "metadata header of " + std::to_string(header_bytes.size()) +
                        " bytes does not hold " + std::to_string(count) + " entries (needs " +
                        std::to_string(2 + kEntryHeaderSize * count) + ")");
  }
  struct Sizes {
    std::uint16_t key_size;
    std::uint16_t encoding;
    std::uint32_t value_size;
  };
  std::vector<Sizes> sizes(count);
  std::uint64_t total = 0;
  for (Sizes& s : sizes) {
    s.key_size = header.U16("metadata KEY_SIZE");
    s.encoding = header.U16("metadata VALUE_ENCODING");
    s.value_size = header.U32("metadata VALUE_SIZE");
    total += std::uint64_t{s.key_size} + s.value_size;
  }
  if (total != data_bytes.size()) {
    throw ProtocolError(prefix + "metadata entries add up to " + std::to_string(total) +
                        " bytes but the extended header says " + std::to_string(data_bytes.size()));
  }
  ByteReader data(data_bytes, what);
  Metadata metadata;
  metadata.entries_.reserve(count);
  for (const Sizes& s : sizes) {
    MetadataEntry entry;
    entry.key = data.String(s.key_size, "metadata key");
    entry.value = data.String(s.value_size, "metadata value");
    entry.encoding = s.encoding;
    if (const std::string problem = EntryProblem(entry.key, entry.value, entry.encoding);
        !problem.empty()) {
      throw ProtocolError(prefix + problem);
    }
    metadata.entries_.push_back(std::move(entry));
  }
  // Sorted copy of the keys: a repeated key is a neighbour (linear search would be quadratic in
  // up to 65535 entries a sender controls).
  std::vector<std::string_view> keys;
  keys.reserve(count);
  for (const MetadataEntry& entry : metadata.entries_) keys.push_back(entry.key);
  std::sort(keys.begin(), keys.end());
  if (const auto repeated = std::adjacent_find(keys.begin(), keys.end()); repeated != keys.end()) {
    throw ProtocolError(prefix + "metadata key '" + std::string(*repeated) + "' is repeated");
  }
  return metadata;
}

}  // namespace ostnav::igtl
