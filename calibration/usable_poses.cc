#include "calibration/usable_poses.h"

#include "core/refused_input.h"

#include <string>

namespace ostnav::calibration {

UsablePoses SelectUsablePoses(const std::vector<TimedPose>& poses, std::string_view what) {
  UsablePoses usable;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const TimedPose& pose = poses[i];
    if (!pose.ok()) {
      ++usable.skipped_count;
      continue;
    }
    const std::string where = std::string(what) + ": pose " + std::to_string(i);
    if (!pose.transform.matrix().allFinite()) {
      throw RefusedInput(where + " is marked OK but has a number that is not finite");
    }
    if (std::string problem = RotationProblem(pose.transform.linear()); !problem.empty()) {
      throw RefusedInput(where + " is marked OK but its " + problem);
    }
    usable.poses.push_back(pose.transform);
    usable.input_index.push_back(i);
  }
  return usable;
}

}  // namespace ostnav::calibration
