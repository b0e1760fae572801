#pragma once
// Internal helpers shared by the ASCII decoders and encoders of ndi/: a bounds-checked cursor
// over reply text and fixed-width hex and signed-decimal fields. Not part of the public API.

#include "ndi/decode_error.h"

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace ostnav::ndi::detail {

// Reads fixed-width fields from the front of a text, never past its end.
class TextCursor {
 public:
  TextCursor(std::string_view text, std::string_view what) : text_(text), what_(what) {}

  std::size_t offset() const { return offset_; }
  std::size_t remaining() const { return text_.size() - offset_; }
  bool AtEnd() const { return offset_ == text_.size(); }
  std::string_view Rest() const { return text_.substr(offset_); }

  // True (and consumes it) if the text continues with `word`.
  bool Consume(std::string_view word);
  // Takes `width` characters, or nullopt if fewer remain.
  std::optional<std::string_view> Take(std::size_t width);

  // Unsigned hex field of `width` digits (either case); kMalformed if absent or not hex.
  Result<std::uint64_t> Hex(std::size_t width);
  // Sign and `digits` decimal digits over a divisor: "+08126" with divisor 1e4 is 0.8126.
  Result<double> Signed(std::size_t digits, double divisor);

  // Errors naming the reply and the current offset. The cursor runs over a frame whose framing
  // and CRC were already verified, so running out of text means a count or length inside the
  // reply lies: kMalformed, not kTruncated.
  DecodeError EndedHere(std::string_view expected) const;
  DecodeError MalformedHere(std::string_view problem) const;

 private:
  std::string_view text_;
  std::string_view what_;
  std::size_t offset_ = 0;
};

// Appends `value` as `width` uppercase hex digits. The value must fit (the caller checks).
void AppendHex(std::string& out, std::uint64_t value, std::size_t width);
// Appends a sign and `digits` decimal digits of round(value * divisor). Returns false (and appends
// nothing) when the value is not finite or does not fit in that many digits.
bool AppendSigned(std::string& out, double value, std::size_t digits, double divisor);

std::optional<int> HexDigitValue(char c);

}  // namespace ostnav::ndi::detail
