#include "ndi/decode_error.h"

#include <stdexcept>

namespace ostnav::ndi {

std::string_view ToString(DecodeError::Kind kind) {
  switch (kind) {
    case DecodeError::Kind::kBadCrc:
      return "bad CRC";
    case DecodeError::Kind::kTruncated:
      return "truncated";
    case DecodeError::Kind::kMalformed:
      return "malformed";
    case DecodeError::Kind::kDeviceError:
      return "device error";
    case DecodeError::Kind::kUnsupported:
      return "unsupported";
  }
  return "unknown";
}

void ThrowValueOfFailedResult(const DecodeError& error) {
  throw std::logic_error("value() of a failed Result: " + error.message);
}

}  // namespace ostnav::ndi
