#include "core/pose_status.h"

#include <algorithm>
#include <cctype>

namespace ostnav {

std::string_view ToString(PoseStatus status) {
  switch (status) {
    case PoseStatus::kOk:
      return "OK";
    case PoseStatus::kMissing:
      return "MISSING";
    case PoseStatus::kOutOfVolume:
      return "OUT_OF_VOLUME";
    case PoseStatus::kPartiallyOutOfVolume:
      return "PARTIALLY_OUT_OF_VOLUME";
    case PoseStatus::kInvalid:
      return "INVALID";
  }
  return "INVALID";
}

std::optional<PoseStatus> PoseStatusFromString(std::string_view text) {
  std::string upper(text);
  std::transform(upper.begin(), upper.end(), upper.begin(),
                 [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
  if (upper == "OK") return PoseStatus::kOk;
  if (upper == "MISSING" || upper == "OUT_OF_VIEW" || upper == "REQ_TIMEOUT") {
    return PoseStatus::kMissing;
  }
  if (upper == "OUT_OF_VOLUME") return PoseStatus::kOutOfVolume;
  if (upper == "PARTIALLY_OUT_OF_VOLUME") return PoseStatus::kPartiallyOutOfVolume;
  if (upper == "INVALID" || upper == "PATH_NOT_FOUND" || upper == "SWITCH1_IS_ON" ||
      upper == "SWITCH2_IS_ON" || upper == "SWITCH3_IS_ON") {
    return PoseStatus::kInvalid;
  }
  return std::nullopt;
}

PoseStatus CombineStatus(PoseStatus a, PoseStatus b) {
  // Severity order: OK < PARTIALLY_OUT_OF_VOLUME < OUT_OF_VOLUME < MISSING < INVALID.
  auto severity = [](PoseStatus s) {
    switch (s) {
      case PoseStatus::kOk:
        return 0;
      case PoseStatus::kPartiallyOutOfVolume:
        return 1;
      case PoseStatus::kOutOfVolume:
        return 2;
      case PoseStatus::kMissing:
        return 3;
      case PoseStatus::kInvalid:
        return 4;
    }
    return 4;
  };
  return severity(a) >= severity(b) ? a : b;
}

}  // namespace ostnav
