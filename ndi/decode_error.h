#pragma once
// What went wrong when decoding bytes from (or for) an NDI device, and a small result type that
// carries either a decoded value or that error. Decoding never throws on bad input: a bad reply
// is an ordinary outcome on a serial line and must be cheap to reject.
//
//   Result<TrackingReply> reply = DecodeBxReply(bytes, reply_option::kDefault);
//   if (!reply) { OSTNAV_LOG_WARNING(reply.error().message); return; }
//   for (const HandleRecord& h : reply->handles) ...

#include <string>
#include <string_view>
#include <utility>
#include <variant>

namespace ostnav::ndi {

struct DecodeError {
  enum class Kind {
    kBadCrc,       // the CRC does not match the bytes it covers
    kTruncated,    // the frame ends before its own framing says it should
    kMalformed,    // the bytes are complete but break the format (a length that lies, a bad digit)
    kDeviceError,  // the device answered ERRORxx; device_code holds xx
    kUnsupported,  // well-formed, but uses a feature this codec does not decode (a reply option)
  };
  Kind kind = Kind::kMalformed;
  std::string message;  // what and where: "TX reply: expected a hex digit at offset 17"
  int device_code = 0;  // the xx of ERRORxx when kind == kDeviceError, otherwise 0
};

// "bad CRC", "truncated", "malformed", "device error", "unsupported".
std::string_view ToString(DecodeError::Kind kind);

// Either a T or a DecodeError. Test it with `if (result)` before using value() or ->.
template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : state_(std::in_place_index<0>, std::move(value)) {}  // NOLINT: implicit
  Result(DecodeError error) : state_(std::in_place_index<1>, std::move(error)) {}  // NOLINT

  bool ok() const { return state_.index() == 0; }
  explicit operator bool() const { return ok(); }

  // Using the value of a failed result is a programming error: it throws std::logic_error with
  // the decode error's message.
  const T& value() const& { return CheckedValue(), std::get<0>(state_); }
  T& value() & { return CheckedValue(), std::get<0>(state_); }
  T&& value() && { return CheckedValue(), std::move(std::get<0>(state_)); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }
  const T& operator*() const& { return value(); }

  // Only valid when !ok().
  const DecodeError& error() const { return std::get<1>(state_); }

 private:
  void CheckedValue() const;
  std::variant<T, DecodeError> state_;
};

// Throws std::logic_error("value() of a failed Result: <message>").
[[noreturn]] void ThrowValueOfFailedResult(const DecodeError& error);

template <typename T>
void Result<T>::CheckedValue() const {
  if (!ok()) ThrowValueOfFailedResult(error());
}

// Shorthands for building errors.
inline DecodeError BadCrc(std::string message) {
  return {DecodeError::Kind::kBadCrc, std::move(message), 0};
}
inline DecodeError Truncated(std::string message) {
  return {DecodeError::Kind::kTruncated, std::move(message), 0};
}
inline DecodeError Malformed(std::string message) {
  return {DecodeError::Kind::kMalformed, std::move(message), 0};
}
inline DecodeError Unsupported(std::string message) {
  return {DecodeError::Kind::kUnsupported, std::move(message), 0};
}

}  // namespace ostnav::ndi
