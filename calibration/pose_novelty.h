#pragma once
// Accepts a pose into a calibration capture only when it adds information: it moved and turned
// enough since the last accepted pose (SlicerIGT's auto-calibration: at least 3 mm and 5
// degrees). Holding a tool still then fills no buffer with copies of one pose, which would
// make the fit look better than it is.

#include "core/timed_pose.h"

#include <optional>

namespace ostnav::calibration {

struct PoseNoveltyOptions {
  double min_translation_mm = 3.0;
  double min_rotation_deg = 5.0;
};

class PoseNoveltyFilter {
 public:
  explicit PoseNoveltyFilter(PoseNoveltyOptions options = {}) : options_(options) {}

  // True (and remembered as the last accepted) for the first OK pose and for every OK pose that
  // moved at least min_translation_mm and turned at least min_rotation_deg from the last
  // accepted one. Non-OK poses are never accepted.
  bool Accept(const TimedPose& pose);

  int accepted() const { return accepted_; }
  int rejected() const { return rejected_; }
  void Reset();

 private:
  PoseNoveltyOptions options_;
  std::optional<Rigid3> last_;
  int accepted_ = 0;
  int rejected_ = 0;
};

}  // namespace ostnav::calibration
