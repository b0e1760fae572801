#include "ndi/port_handle_replies.h"

#include "core/refused_input.h"
#include "ndi/reply.h"
#include "ndi/text_fields.h"

#include <type_traits>

namespace ostnav::ndi {
namespace {

using detail::TextCursor;

// A reply that must be data (not OKAY, not WARNING).
Result<std::string_view> DataText(std::string_view frame, std::string_view what) {
  const Result<AsciiReply> ascii = DecodeAsciiReply(frame);
  if (!ascii) return ascii.error();
  if (ascii->word != ReplyWord::kData) {
    return Malformed(std::string(what) + ": expected data, got \"" + std::string(ascii->text) +
                     "\"");
  }
  return ascii->text;
}

DecodeError TrailingCharacters(const TextCursor& cursor) {
  return cursor.MalformedHere(std::to_string(cursor.remaining()) + " unexpected characters");
}

void AppendPadded(std::string& out, const std::optional<std::string>& field, std::size_t width,
                  std::string_view name) {
  if (!field) throw RefusedInput("PHINF reply: " + std::string(name) + " requested but absent");
  if (field->size() > width) {
    throw RefusedInput("PHINF reply: " + std::string(name) + " longer than " +
                       std::to_string(width) + " characters");
  }
  out.append(*field);
  out.append(width - field->size(), ' ');
}

template <typename T>
const T& Required(const std::optional<T>& field, std::string_view name) {
  if (!field) throw RefusedInput("PHINF reply: " + std::string(name) + " requested but absent");
  return *field;
}

}  // namespace

Result<std::uint8_t> DecodePhrqReply(std::string_view frame) {
  const Result<std::string_view> text = DataText(frame, "PHRQ reply");
  if (!text) return text.error();
  TextCursor cursor(text.value(), "PHRQ reply");
  const Result<std::uint64_t> handle = cursor.Hex(2);
  if (!handle) return handle.error();
  if (!cursor.AtEnd()) return TrailingCharacters(cursor);
  return static_cast<std::uint8_t>(handle.value());
}

std::string EncodePhrqReply(std::uint8_t handle) {
  std::string text;
  detail::AppendHex(text, handle, 2);
  return FormatAsciiReply(text);
}

Result<std::vector<PhsrEntry>> DecodePhsrReply(std::string_view frame) {
  const Result<std::string_view> text = DataText(frame, "PHSR reply");
  if (!text) return text.error();
  TextCursor cursor(text.value(), "PHSR reply");
  const Result<std::uint64_t> count = cursor.Hex(2);
  if (!count) return count.error();
  std::vector<PhsrEntry> entries;
  entries.reserve(static_cast<std::size_t>(count.value()));
  for (std::uint64_t i = 0; i < count.value(); ++i) {
    const Result<std::uint64_t> handle = cursor.Hex(2);
    if (!handle) return handle.error();
    const Result<std::uint64_t> status = cursor.Hex(3);
    if (!status) return status.error();
    entries.push_back({static_cast<std::uint8_t>(handle.value()),
                       SetupPortStatus{static_cast<std::uint32_t>(status.value())}});
  }
  if (!cursor.AtEnd()) return TrailingCharacters(cursor);
  return entries;
}

std::string EncodePhsrReply(const std::vector<PhsrEntry>& entries) {
  if (entries.size() > 0xFF) throw RefusedInput("PHSR reply: more than 255 handles");
  std::string text;
  detail::AppendHex(text, entries.size(), 2);
  for (const PhsrEntry& entry : entries) {
    if (entry.status.bits > 0xFFF) throw RefusedInput("PHSR reply: status over 12 bits");
    detail::AppendHex(text, entry.handle, 2);
    detail::AppendHex(text, entry.status.bits, 3);
  }
  return FormatAsciiReply(text);
}

Result<PhinfReply> DecodePhinfReply(std::string_view frame, std::uint16_t option) {
  if (option == 0) option = phinf_option::kToolInfo;
  if (option > 0x007F) {
    return Unsupported("PHINF option " + std::to_string(option) + ": only 0001-0040 are decoded");
  }
  const Result<std::string_view> text = DataText(frame, "PHINF reply");
  if (!text) return text.error();
  PhinfReply reply;
  if (text.value() == "UNOCCUPIED") {
    reply.unoccupied = true;
    return reply;
  }
  TextCursor cursor(text.value(), "PHINF reply");
  auto hex = [&cursor](std::size_t width, auto& out) -> std::optional<DecodeError> {
    const Result<std::uint64_t> value = cursor.Hex(width);
    if (!value) return value.error();
    out = static_cast<std::remove_reference_t<decltype(out)>>(value.value());
    return std::nullopt;
  };
  auto chars = [&cursor](std::size_t width, std::string_view name) -> Result<std::string> {
    const std::optional<std::string_view> field = cursor.Take(width);
    if (!field) return cursor.EndedHere(name);
    return std::string(*field);
  };

  if (option & phinf_option::kToolInfo) {
    PhinfToolInfo info;
    std::uint32_t switches = 0, leds = 0, reserved = 0;
    if (auto e = hex(2, info.main_type)) return *e;
    if (auto e = hex(1, switches)) return *e;
    if (auto e = hex(1, leds)) return *e;
    if (auto e = hex(2, reserved)) return *e;
    if (auto e = hex(2, info.subtype)) return *e;
    info.switch_count = static_cast<int>(switches);
    info.visible_led_count = static_cast<int>(leds);
    Result<std::string> manufacturer = chars(12, "the 12-character manufacturer");
    if (!manufacturer) return manufacturer.error();
    info.manufacturer = std::move(manufacturer).value();
    Result<std::string> revision = chars(3, "the 3-character revision");
    if (!revision) return revision.error();
    info.revision = std::move(revision).value();
    if (auto e = hex(8, info.serial_number)) return *e;
    if (auto e = hex(2, info.port_status.bits)) return *e;
    reply.tool_info = info;
  }
  if (option & phinf_option::kCurrentFlags) {
    std::uint32_t flags = 0;
    if (auto e = hex(8, flags)) return *e;
    reply.current_flags = flags;
  }
  if (option & phinf_option::kPartNumber) {
    Result<std::string> part = chars(20, "the 20-character part number");
    if (!part) return part.error();
    reply.part_number = std::move(part).value();
  }
  if (option & phinf_option::kSwitchesAndLeds) {
    std::uint8_t value = 0;
    if (auto e = hex(2, value)) return *e;
    reply.switches_and_leds = value;
  }
  if (option & phinf_option::kMarkerType) {
    std::uint8_t value = 0;
    if (auto e = hex(2, value)) return *e;
    reply.marker_type = value;
  }
  if (option & phinf_option::kLocation) {
    Result<std::string> location = chars(14, "the 14-character location");
    if (!location) return location.error();
    reply.location = std::move(location).value();
  }
  if (option & phinf_option::kGpioStates) {
    std::uint16_t value = 0;
    if (auto e = hex(4, value)) return *e;
    reply.gpio_states = value;
  }
  if (!cursor.AtEnd()) return TrailingCharacters(cursor);
  return reply;
}

std::string EncodePhinfReply(const PhinfReply& reply, std::uint16_t option) {
  if (option == 0) option = phinf_option::kToolInfo;
  if (reply.unoccupied) return FormatAsciiReply("UNOCCUPIED");
  std::string text;
  if (option & phinf_option::kToolInfo) {
    const PhinfToolInfo& info = Required(reply.tool_info, "tool info (0001)");
    if (info.switch_count < 0 || info.switch_count > 15 || info.visible_led_count < 0 ||
        info.visible_led_count > 15 || info.port_status.bits > 0xFF) {
      throw RefusedInput("PHINF reply: a tool-info field does not fit its digits");
    }
    detail::AppendHex(text, info.main_type, 2);
    detail::AppendHex(text, static_cast<std::uint64_t>(info.switch_count), 1);
    detail::AppendHex(text, static_cast<std::uint64_t>(info.visible_led_count), 1);
    text.append("00");
    detail::AppendHex(text, info.subtype, 2);
    AppendPadded(text, info.manufacturer, 12, "manufacturer");
    AppendPadded(text, info.revision, 3, "revision");
    detail::AppendHex(text, info.serial_number, 8);
    detail::AppendHex(text, info.port_status.bits, 2);
  }
  if (option & phinf_option::kCurrentFlags) {
    detail::AppendHex(text, Required(reply.current_flags, "current flags (0002)"), 8);
  }
  if (option & phinf_option::kPartNumber) {
    AppendPadded(text, reply.part_number, 20, "part number (0004)");
  }
  if (option & phinf_option::kSwitchesAndLeds) {
    detail::AppendHex(text, Required(reply.switches_and_leds, "switches and LEDs (0008)"), 2);
  }
  if (option & phinf_option::kMarkerType) {
    detail::AppendHex(text, Required(reply.marker_type, "marker type (0010)"), 2);
  }
  if (option & phinf_option::kLocation) AppendPadded(text, reply.location, 14, "location (0020)");
  if (option & phinf_option::kGpioStates) {
    detail::AppendHex(text, Required(reply.gpio_states, "GPIO states (0040)"), 4);
  }
  return FormatAsciiReply(text);
}

std::string TrimTrailing(std::string_view text) {
  std::size_t end = text.size();
  while (end > 0 && (text[end - 1] == ' ' || text[end - 1] == '\0')) --end;
  return std::string(text.substr(0, end));
}

}  // namespace ostnav::ndi
