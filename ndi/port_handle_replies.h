#pragma once
// Replies of the port-handle commands used to bring tools up (API Guide pp.91-103;
// shared/ref/ndi-combined-api.md §2.3): PHRQ (request a handle), PHSR (list handles) and PHINF
// (a handle's tool identity). Each decoder takes the whole ASCII frame and verifies its CRC;
// each encoder (simulator side) returns the whole frame with CRC and CR.

#include "ndi/decode_error.h"
#include "ndi/status_bits.h"

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace ostnav::ndi {

// PHRQ: the handle the device assigned ("04" + CRC).
Result<std::uint8_t> DecodePhrqReply(std::string_view frame);
std::string EncodePhrqReply(std::uint8_t handle);

// PHSR: the handles matching the request's filter, each with its 12-bit port status.
struct PhsrEntry {
  std::uint8_t handle = 0;
  SetupPortStatus status;
  friend bool operator==(const PhsrEntry&, const PhsrEntry&) = default;
};
// "0101031" -> {handle 0x01, status 0x031}.
Result<std::vector<PhsrEntry>> DecodePhsrReply(std::string_view frame);
// Throws RefusedInput for more than 255 entries or a status over 0xFFF.
std::string EncodePhsrReply(const std::vector<PhsrEntry>& entries);

// PHINF reply options (they can be OR'd; fields come back in increasing option order).
namespace phinf_option {
inline constexpr std::uint16_t kToolInfo = 0x0001;         // 33 characters
inline constexpr std::uint16_t kCurrentFlags = 0x0002;     // 8 hex digits
inline constexpr std::uint16_t kPartNumber = 0x0004;       // 20 characters
inline constexpr std::uint16_t kSwitchesAndLeds = 0x0008;  // 2 hex digits
inline constexpr std::uint16_t kMarkerType = 0x0010;       // 2 hex digits
inline constexpr std::uint16_t kLocation = 0x0020;         // 14 characters
inline constexpr std::uint16_t kGpioStates = 0x0040;       // 4 hex digits
}  // namespace phinf_option

// PHINF option 0001: what the tool says it is.
struct PhinfToolInfo {
  std::uint8_t main_type = 0;  // 01 reference, 02 probe, 03 button box, ... (as in the .rom)
  int switch_count = 0;
  int visible_led_count = 0;
  std::uint8_t subtype = 0;
  std::string manufacturer;         // 12 characters, trailing spaces kept as sent
  std::string revision;             // 3 characters
  std::uint32_t serial_number = 0;  // 8 hex digits: sequence, day, month, year-1900 bit fields
  SetupPortStatus port_status;      // 2 hex digits
  friend bool operator==(const PhinfToolInfo&, const PhinfToolInfo&) = default;
};

// Each field is present when its option was requested and the handle is occupied.
struct PhinfReply {
  bool unoccupied = false;                 // the reply was UNOCCUPIED: no tool definition assigned
  std::optional<PhinfToolInfo> tool_info;  // 0001
  std::optional<std::uint32_t> current_flags;     // 0002
  std::optional<std::string> part_number;         // 0004, 20 characters as sent
  std::optional<std::uint8_t> switches_and_leds;  // 0008
  std::optional<std::uint8_t> marker_type;        // 0010: bits 0-2 wavelength, 3-7 marker type
  std::optional<std::string> location;            // 0020, 14 characters
  std::optional<std::uint16_t> gpio_states;       // 0040
  friend bool operator==(const PhinfReply&, const PhinfReply&) = default;
};

// Decodes a PHINF reply to `option` (the option sent; 0 means 0001 as on the device). Bits
// above 0x0040 are kUnsupported.
Result<PhinfReply> DecodePhinfReply(std::string_view frame, std::uint16_t option);
// Formats the fields `option` asks for (or UNOCCUPIED). Throws RefusedInput when a requested
// field is absent or a string does not have its fixed width (short strings are space-padded).
std::string EncodePhinfReply(const PhinfReply& reply, std::uint16_t option);

// A part number as NDI pads it ("8700340" + 13 spaces), trimmed for comparison.
std::string TrimTrailing(std::string_view text);

}  // namespace ostnav::ndi
