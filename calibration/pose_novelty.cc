#include "calibration/pose_novelty.h"

#include <cmath>

namespace ostnav::calibration {

bool PoseNoveltyFilter::Accept(const TimedPose& pose) {
  const bool novel = [&] {
    if (!pose.ok() || !pose.transform.matrix().allFinite()) return false;
    if (!last_) return true;
    const double moved = (pose.transform.translation() - last_->translation()).norm();
    const double turned_deg =
        DegreesFromRadians(RotationAngleBetween(pose.transform.linear(), last_->linear()));
    return moved >= options_.min_translation_mm && turned_deg >= options_.min_rotation_deg;
  }();
  if (novel) {
    last_ = pose.transform;
    ++accepted_;
  } else {
    ++rejected_;
  }
  return novel;
}

void PoseNoveltyFilter::Reset() {
  last_.reset();
  accepted_ = rejected_ = 0;
}

}  // namespace ostnav::calibration
