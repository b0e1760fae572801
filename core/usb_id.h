#pragma once
// A USB vendor:product id, as configs write it ("0403:6001", hex) and as libusb reports it.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace ostnav {

struct UsbId {
  std::uint16_t vendor = 0;
  std::uint16_t product = 0;
  bool operator==(const UsbId&) const = default;
};

// "vvvv:pppp", exactly four hex digits each; nullopt for anything else.
std::optional<UsbId> ParseUsbId(std::string_view text);
// "0403:6001"
std::string ToString(const UsbId& id);

}  // namespace ostnav
