#include "ndi/tx_reply.h"

#include "core/refused_input.h"
#include "ndi/checked_pose.h"
#include "ndi/reply.h"
#include "ndi/text_fields.h"

namespace ostnav::ndi {
namespace {

using detail::TextCursor;

constexpr double kQuaternionDivisor = 1e4;  // ±X.XXXX
constexpr double kPositionDivisor = 1e2;    // ±XXXX.XX mm
constexpr double kErrorDivisor = 1e4;       // ±X.XXXX mm
constexpr std::size_t kQuaternionDigits = 5;
constexpr std::size_t kPositionDigits = 6;
constexpr std::size_t kErrorDigits = 5;

Result<std::uint16_t> CheckOption(std::uint16_t option) {
  if (option == 0) option = reply_option::kTransforms;
  constexpr std::uint16_t kDecoded = reply_option::kTransforms | reply_option::kReportOutOfVolume |
                                     reply_option::kStrayPassiveMarkers;
  if (option & ~kDecoded) {
    return Unsupported("TX reply option " + std::to_string(option) +
                       ": only 0001, 0800 and 1000 are decoded");
  }
  if (!(option & reply_option::kTransforms)) {
    return Unsupported("TX reply option without 0001 (transforms) is not decoded");
  }
  return option;
}

// The record after the handle: pose, MISSING or DISABLED/UNOCCUPIED, then LF.
Result<HandleRecord> DecodeRecord(TextCursor& cursor, std::uint8_t handle) {
  HandleRecord record;
  record.handle = handle;
  if (cursor.Consume("DISABLED") || cursor.Consume("UNOCCUPIED")) {
    record.status = HandleStatus::kDisabled;
  } else {
    if (cursor.Consume("MISSING")) {
      record.status = HandleStatus::kMissing;
    } else {
      record.status = HandleStatus::kValid;
      for (std::size_t i = 0; i < 4; ++i) {
        const Result<double> q = cursor.Signed(kQuaternionDigits, kQuaternionDivisor);
        if (!q) return q.error();
        record.ndi_pose[i] = q.value();
      }
      for (std::size_t i = 4; i < 7; ++i) {
        const Result<double> t = cursor.Signed(kPositionDigits, kPositionDivisor);
        if (!t) return t.error();
        record.ndi_pose[i] = t.value();
      }
      const Result<double> error = cursor.Signed(kErrorDigits, kErrorDivisor);
      if (!error) return error.error();
      record.rms_error_mm = error.value();
      Result<Rigid3> pose = detail::CheckedPose(record.ndi_pose, "TX reply", handle);
      if (!pose) return pose.error();
      record.tool_to_tracker = pose.value();
    }
    const Result<std::uint64_t> port_status = cursor.Hex(8);
    if (!port_status) return port_status.error();
    const Result<std::uint64_t> frame = cursor.Hex(8);
    if (!frame) return frame.error();
    record.port_status.bits = static_cast<std::uint32_t>(port_status.value());
    record.frame_number = static_cast<std::uint32_t>(frame.value());
  }
  if (!cursor.Consume("\n")) {
    if (cursor.AtEnd()) return cursor.EndedHere("LF after the handle's record");
    return cursor.MalformedHere("expected LF after the handle's record");
  }
  return record;
}

Result<std::vector<StrayMarker>> DecodeStrays(TextCursor& cursor, bool with_out_of_volume) {
  const Result<std::uint64_t> count = cursor.Hex(2);
  if (!count) return count.error();
  std::vector<StrayMarker> strays(static_cast<std::size_t>(count.value()));
  const std::size_t flag_digits = (strays.size() + 3) / 4;
  const std::optional<std::string_view> flags = cursor.Take(flag_digits);
  if (!flags) return cursor.EndedHere("the strays' out-of-volume digits");
  for (std::size_t k = 0; k < strays.size(); ++k) {
    // Marker 1 (k = 0) is bit 0 of the right-most digit.
    const std::optional<int> digit = detail::HexDigitValue((*flags)[flag_digits - 1 - k / 4]);
    if (!digit) return cursor.MalformedHere("bad out-of-volume digit in the strays");
    strays[k].out_of_volume = (*digit >> (k % 4)) & 1;
  }
  for (StrayMarker& stray : strays) {
    if (stray.out_of_volume && !with_out_of_volume) continue;
    Eigen::Vector3d position;
    for (int axis = 0; axis < 3; ++axis) {
      const Result<double> value = cursor.Signed(kPositionDigits, kPositionDivisor);
      if (!value) return value.error();
      position[axis] = value.value();
    }
    stray.position_mm = position;
  }
  return strays;
}

void Append(std::string& out, double value, std::size_t digits, double divisor,
            std::string_view field) {
  if (!detail::AppendSigned(out, value, digits, divisor)) {
    throw RefusedInput("TX reply: " + std::string(field) + " value " + std::to_string(value) +
                       " does not fit its field");
  }
}

}  // namespace

Result<TrackingReply> DecodeTxReply(std::string_view frame, std::uint16_t option_requested) {
  const Result<AsciiReply> ascii = DecodeAsciiReply(frame);
  if (!ascii) return ascii.error();
  const Result<std::uint16_t> option = CheckOption(option_requested);
  if (!option) return option.error();

  TextCursor cursor(ascii->text, "TX reply");
  const Result<std::uint64_t> count = cursor.Hex(2);
  if (!count) return count.error();

  TrackingReply reply;
  reply.handles.reserve(static_cast<std::size_t>(count.value()));
  for (std::uint64_t i = 0; i < count.value(); ++i) {
    const Result<std::uint64_t> handle = cursor.Hex(2);
    if (!handle) return handle.error();
    Result<HandleRecord> record = DecodeRecord(cursor, static_cast<std::uint8_t>(handle.value()));
    if (!record) return record.error();
    reply.handles.push_back(std::move(record).value());
  }
  if (option.value() & reply_option::kStrayPassiveMarkers) {
    Result<std::vector<StrayMarker>> strays =
        DecodeStrays(cursor, option.value() & reply_option::kReportOutOfVolume);
    if (!strays) return strays.error();
    reply.strays = std::move(strays).value();
  }
  const Result<std::uint64_t> system_status = cursor.Hex(4);
  if (!system_status) return system_status.error();
  reply.system_status.bits = static_cast<std::uint16_t>(system_status.value());
  if (!cursor.AtEnd()) {
    return cursor.MalformedHere(std::to_string(cursor.remaining()) +
                                " characters after the system status");
  }
  return reply;
}

std::string EncodeTxReply(const TrackingReply& reply, std::uint16_t option_requested) {
  const Result<std::uint16_t> option = CheckOption(option_requested);
  if (!option) throw RefusedInput(option.error().message);
  if (reply.handles.size() > 0xFF) throw RefusedInput("TX reply: more than 255 handles");

  std::string text;
  text.reserve(4 + reply.handles.size() * 72 + reply.strays.size() * 21 + 16);
  detail::AppendHex(text, reply.handles.size(), 2);
  for (const HandleRecord& record : reply.handles) {
    detail::AppendHex(text, record.handle, 2);
    switch (record.status) {
      case HandleStatus::kDisabled:
        text.append("DISABLED");
        break;
      case HandleStatus::kMissing:
        text.append("MISSING");
        break;
      case HandleStatus::kValid:
        for (std::size_t i = 0; i < 4; ++i) {
          Append(text, record.ndi_pose[i], kQuaternionDigits, kQuaternionDivisor, "quaternion");
        }
        for (std::size_t i = 4; i < 7; ++i) {
          Append(text, record.ndi_pose[i], kPositionDigits, kPositionDivisor, "translation");
        }
        Append(text, record.rms_error_mm, kErrorDigits, kErrorDivisor, "error");
        break;
    }
    if (record.status != HandleStatus::kDisabled) {
      detail::AppendHex(text, record.port_status.bits, 8);
      detail::AppendHex(text, record.frame_number, 8);
    }
    text.push_back('\n');
  }
  if (option.value() & reply_option::kStrayPassiveMarkers) {
    if (reply.strays.size() > 0xFF) throw RefusedInput("TX reply: more than 255 strays");
    const bool with_out_of_volume = option.value() & reply_option::kReportOutOfVolume;
    detail::AppendHex(text, reply.strays.size(), 2);
    const std::size_t flag_digits = (reply.strays.size() + 3) / 4;
    std::string flags(flag_digits, '0');
    for (std::size_t k = 0; k < reply.strays.size(); ++k) {
      if (!reply.strays[k].out_of_volume) continue;
      char& digit = flags[flag_digits - 1 - k / 4];
      const int value = *detail::HexDigitValue(digit) | (1 << (k % 4));
      digit = "0123456789ABCDEF"[value];
    }
    text.append(flags);
    for (const StrayMarker& stray : reply.strays) {
      if (stray.out_of_volume && !with_out_of_volume) continue;
      if (!stray.position_mm) throw RefusedInput("TX reply: a stray marker without a position");
      for (int axis = 0; axis < 3; ++axis) {
        Append(text, (*stray.position_mm)[axis], kPositionDigits, kPositionDivisor, "stray");
      }
    }
  }
  detail::AppendHex(text, reply.system_status.bits, 4);
  return FormatAsciiReply(text);
}

}  // namespace ostnav::ndi
