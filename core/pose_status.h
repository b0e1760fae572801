#pragma once
// The status of a pose, as trackers, files and the wire report it. Only kOk may be drawn as
// valid; every other value means "do not trust this pose" and says why.

#include <optional>
#include <string>
#include <string_view>

namespace ostnav {

enum class PoseStatus {
  kOk,                    // measured and inside the measurement volume
  kMissing,               // not seen (line of sight, not reported, or stale)
  kOutOfVolume,           // seen, but outside the characterised measurement volume
  kPartiallyOutOfVolume,  // some markers outside the volume: accuracy reduced
  kInvalid,               // no usable pose (disabled handle, bad data, unknown)
};

// "OK", "MISSING", "OUT_OF_VOLUME", "PARTIALLY_OUT_OF_VOLUME", "INVALID".
std::string_view ToString(PoseStatus status);

// Reads our five names and the other status names PLUS writes in sequence files (case-insensitive):
// OUT_OF_VIEW and REQ_TIMEOUT read as MISSING; SWITCH*_IS_ON and PATH_NOT_FOUND read as INVALID
// (PLUS does not treat them as valid poses either). Anything else: nullopt.
std::optional<PoseStatus> PoseStatusFromString(std::string_view text);

// The status of a composition of poses: OK only if every part is OK; otherwise the most severe.
PoseStatus CombineStatus(PoseStatus a, PoseStatus b);

}  // namespace ostnav
