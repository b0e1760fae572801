#pragma once
// Metadata of a v3 message (header version 2): ordered key/value pairs, each value with its
// character encoding (IANA MIBenum: kEncodingUsAscii = 3, kEncodingUtf8 = 106). PLUS and 3D
// Slicer put status here ("TransformStatus" = "OK", "TransformValid" = "true") and the full
// device name when it is longer than the header's 20 bytes ("IGTL_DEVICE_NAME").
//
// On the wire, after the message content:
//   metadata header: COUNT u16, then per entry KEY_SIZE u16 | VALUE_ENCODING u16 | VALUE_SIZE u32
//   metadata:        KEY bytes, VALUE bytes, for each entry in the same order
// The extended header gives the sizes of both parts.

#include "igtl/text_encoding.h"

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace ostnav::igtl {

struct MetadataEntry {
  std::string key;  // non-empty US-ASCII
  std::string value;
  std::uint16_t encoding = kEncodingUsAscii;
  bool operator==(const MetadataEntry&) const = default;
};

class Metadata {
 public:
  // Gives `key` the value: replaces an existing key's value in place, otherwise appends. Throws
  // ProtocolError if the key is empty, not US-ASCII or over 65535 bytes, the value is not valid
  // in its encoding, or there would be more than 65535 entries.
  void Set(std::string_view key, std::string_view value, std::uint16_t encoding = kEncodingUsAscii);
  // The entry with this key, or nullptr.
  const MetadataEntry* Find(std::string_view key) const;

  const std::vector<MetadataEntry>& entries() const { return entries_; }
  bool empty() const { return entries_.empty(); }
  std::size_t size() const { return entries_.size(); }
  bool operator==(const Metadata&) const = default;

 private:
  friend Metadata DecodeMetadata(std::span<const std::uint8_t>, std::span<const std::uint8_t>,
                                 std::string_view);
  std::vector<MetadataEntry> entries_;
};

// Byte sizes of the two parts on the wire: 2 + 8 * entries, and the sum of key and value sizes.
std::size_t MetadataHeaderSize(const Metadata& metadata);
std::size_t MetadataDataSize(const Metadata& metadata);

// Appends the metadata header, then the keys and values.
void AppendMetadata(const Metadata& metadata, std::vector<std::uint8_t>& out);

// Reads metadata from its two parts as the extended header delimits them. An empty
// `header_bytes` means no metadata (then `data_bytes` must be empty too). Throws ProtocolError,
// prefixed with `what`, if the count, the entry sizes and the part sizes do not add up, a key is
// repeated, or a value is not valid in its declared encoding.
Metadata DecodeMetadata(std::span<const std::uint8_t> header_bytes,
                        std::span<const std::uint8_t> data_bytes, std::string_view what);

}  // namespace ostnav::igtl
