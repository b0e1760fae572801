#include "ndi/text_fields.h"

#include <cmath>

namespace ostnav::ndi::detail {

std::optional<int> HexDigitValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return std::nullopt;
}

bool TextCursor::Consume(std::string_view word) {
  if (text_.substr(offset_).starts_with(word)) {
    offset_ += word.size();
    return true;
  }
  return false;
}

std::optional<std::string_view> TextCursor::Take(std::size_t width) {
  if (remaining() < width) return std::nullopt;
  const std::string_view field = text_.substr(offset_, width);
  offset_ += width;
  return field;
}

Result<std::uint64_t> TextCursor::Hex(std::size_t width) {
  if (remaining() < width) return EndedHere(std::to_string(width) + " hex digits");
  std::uint64_t value = 0;
  for (std::size_t i = 0; i < width; ++i) {
    const std::optional<int> digit = HexDigitValue(text_[offset_ + i]);
    if (!digit) {
      offset_ += i;
      return MalformedHere("expected a hex digit");
    }
    value = (value << 4) | static_cast<std::uint64_t>(*digit);
  }
  offset_ += width;
  return value;
}

Result<double> TextCursor::Signed(std::size_t digits, double divisor) {
  if (remaining() < digits + 1) {
    return EndedHere("a sign and " + std::to_string(digits) + " digits");
  }
  const char sign = text_[offset_];
  if (sign != '+' && sign != '-') return MalformedHere("expected '+' or '-'");
  std::int64_t magnitude = 0;
  for (std::size_t i = 1; i <= digits; ++i) {
    const char c = text_[offset_ + i];
    if (c < '0' || c > '9') {
      offset_ += i;
      return MalformedHere("expected a decimal digit");
    }
    magnitude = magnitude * 10 + (c - '0');
  }
  offset_ += digits + 1;
  const double value = static_cast<double>(magnitude) / divisor;
  return sign == '-' ? -value : value;
}

DecodeError TextCursor::EndedHere(std::string_view expected) const {
  return Malformed(std::string(what_) + ": ends at offset " + std::to_string(offset_) +
                   ", expected " + std::string(expected));
}

DecodeError TextCursor::MalformedHere(std::string_view problem) const {
  return Malformed(std::string(what_) + ": " + std::string(problem) + " at offset " +
                   std::to_string(offset_));
}

void AppendHex(std::string& out, std::uint64_t value, std::size_t width) {
  static constexpr char kDigits[] = "0123456789ABCDEF";
  const std::size_t start = out.size();
  out.resize(start + width);
  for (std::size_t i = width; i > 0; --i) {
    out[start + i - 1] = kDigits[value & 0xFu];
    value >>= 4;
  }
}

bool AppendSigned(std::string& out, double value, std::size_t digits, double divisor) {
  if (!std::isfinite(value)) return false;
  const double scaled = std::round(std::abs(value) * divisor);
  double limit = 1;
  for (std::size_t i = 0; i < digits; ++i) limit *= 10;
  if (scaled >= limit) return false;
  auto magnitude = static_cast<std::int64_t>(scaled);
  out.push_back(value < 0 && magnitude != 0 ? '-' : '+');
  const std::size_t start = out.size();
  out.resize(start + digits);
  for (std::size_t i = digits; i > 0; --i) {
    out[start + i - 1] = static_cast<char>('0' + magnitude % 10);
    magnitude /= 10;
  }
  return true;
}

}  // namespace ostnav::ndi::detail
