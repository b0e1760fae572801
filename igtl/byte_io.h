#pragma once
// Big-endian reading and writing of the fixed-size fields OpenIGTLink is made of: unsigned
// integers, IEEE float32, and zero-padded character arrays (char[20] names and the like).
//
// ByteWriter appends to a byte vector. ByteReader walks a span and never reads past its end: a
// read that does not fit throws ProtocolError naming the field, its offset and what is left.

#include "igtl/protocol_error.h"

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace ostnav::igtl {

class ByteWriter {
 public:
  explicit ByteWriter(std::vector<std::uint8_t>& out) : out_(out) {}

  void U8(std::uint8_t v) { out_.push_back(v); }
  void U16(std::uint16_t v) { Big(v, 2); }
  void U32(std::uint32_t v) { Big(v, 4); }
  void U64(std::uint64_t v) { Big(v, 8); }
  void I64(std::int64_t v) { U64(static_cast<std::uint64_t>(v)); }
  void F32(float v) { U32(std::bit_cast<std::uint32_t>(v)); }
  void Bytes(std::string_view bytes) { out_.insert(out_.end(), bytes.begin(), bytes.end()); }
  void Bytes(std::span<const std::uint8_t> bytes) {
    out_.insert(out_.end(), bytes.begin(), bytes.end());
  }
  // `text` then zeros up to `size` bytes. The caller has checked text.size() <= size: a text
  // that fills the field exactly has no terminating zero, as in the protocol.
  void FixedString(std::string_view text, std::size_t size) {
    Bytes(text.substr(0, size));
    out_.insert(out_.end(), size - std::min(size, text.size()), 0);
  }

 private:
  void Big(std::uint64_t v, int bytes) {
    for (int shift = 8 * (bytes - 1); shift >= 0; shift -= 8) {
      out_.push_back(static_cast<std::uint8_t>(v >> shift));
    }
  }
  std::vector<std::uint8_t>& out_;
};

class ByteReader {
 public:
  // `what` names the data in error messages ("TRANSFORM 'StylusToTracker'"); it must outlive
  // the reader.
  ByteReader(std::span<const std::uint8_t> bytes, std::string_view what)
      : bytes_(bytes), what_(what) {}

  std::size_t offset() const { return offset_; }
  std::size_t remaining() const { return bytes_.size() - offset_; }

  std::uint8_t U8(const char* field) { return static_cast<std::uint8_t>(Big(1, field)); }
  std::uint16_t U16(const char* field) { return static_cast<std::uint16_t>(Big(2, field)); }
  std::uint32_t U32(const char* field) { return static_cast<std::uint32_t>(Big(4, field)); }
  std::uint64_t U64(const char* field) { return Big(8, field); }
  std::int64_t I64(const char* field) { return static_cast<std::int64_t>(Big(8, field)); }
  float F32(const char* field) { return std::bit_cast<float>(U32(field)); }
  std::span<const std::uint8_t> Bytes(std::size_t size, const char* field) {
    Need(size, field);
    const auto view = bytes_.subspan(offset_, size);
    offset_ += size;
    return view;
  }
  std::string String(std::size_t size, const char* field) {
    const auto view = Bytes(size, field);
    return std::string(view.begin(), view.end());
  }
  // A zero-padded char[size]: the text up to the first zero (all of it if there is none).
  std::string FixedString(std::size_t size, const char* field) {
    const auto view = Bytes(size, field);
    const void* zero = std::memchr(view.data(), 0, size);
    const std::size_t length =
        zero ? static_cast<std::size_t>(static_cast<const std::uint8_t*>(zero) - view.data())
             : size;
    return std::string(view.begin(), view.begin() + length);
  }

 private:
  void Need(std::size_t size, const char* field) const {
    if (size > remaining()) {
      throw ProtocolError(std::string(what_) + ": " + field + " needs " + std::to_string(size) +
                          " bytes at offset " + std::to_string(offset_) + ", only " +
                          std::to_string(remaining()) + " left");
    }
  }
  std::uint64_t Big(int bytes, const char* field) {
    Need(static_cast<std::size_t>(bytes), field);
    std::uint64_t v = 0;
    for (int i = 0; i < bytes; ++i) v = (v << 8) | bytes_[offset_ + static_cast<std::size_t>(i)];
    offset_ += static_cast<std::size_t>(bytes);
    return v;
  }

  std::span<const std::uint8_t> bytes_;
  std::string_view what_;
  std::size_t offset_ = 0;
};

}  // namespace ostnav::igtl
