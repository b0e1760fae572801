#include "core/usb_id.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdio>

namespace ostnav {
namespace {

bool ParseHex4(std::string_view digits, std::uint16_t& value) {
  if (digits.size() != 4 || !std::all_of(digits.begin(), digits.end(), [](char c) {
        return std::isxdigit(static_cast<unsigned char>(c)) != 0;
      })) {
    return false;
  }
  return std::from_chars(digits.data(), digits.data() + digits.size(), value, 16).ec == std::errc();
}

}  // namespace

std::optional<UsbId> ParseUsbId(std::string_view text) {
  UsbId id;
  if (text.size() != 9 || text[4] != ':' || !ParseHex4(text.substr(0, 4), id.vendor) ||
      !ParseHex4(text.substr(5, 4), id.product)) {
    return std::nullopt;
  }
  return id;
}

std::string ToString(const UsbId& id) {
  char text[10];
  std::snprintf(text, sizeof(text), "%04x:%04x", id.vendor, id.product);
  return text;
}

}  // namespace ostnav
