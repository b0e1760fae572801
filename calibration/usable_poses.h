#pragma once
// The poses a calibration may use: the OK ones. Non-OK poses (missing, out of volume) are
// skipped and counted; an OK pose that is not a finite rigid transform is bad data, not noise,
// and refuses the whole input.

#include "core/timed_pose.h"

#include <cstddef>
#include <string_view>
#include <vector>

namespace ostnav::calibration {

struct UsablePoses {
  std::vector<Rigid3> poses;
  std::vector<std::size_t> input_index;  // where each usable pose was in the input
  int skipped_count = 0;                 // input poses that were not OK
};

// Throws RefusedInput naming `what` ("pivot calibration") and the pose index for an OK pose with
// a number that is not finite or a rotation that is not orthonormal.
UsablePoses SelectUsablePoses(const std::vector<TimedPose>& poses, std::string_view what);

}  // namespace ostnav::calibration
