#include "verify/shaft_dwell.h"

#include "core/rigid_transform.h"

#include <algorithm>
#include <cmath>

namespace ostnav::verify {
namespace {

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return DegreesFromRadians(std::acos(std::clamp(a.dot(b), -1.0, 1.0)));
}

}  // namespace

ShaftDwellDetector::ShaftDwellDetector(ShaftDwellOptions options) : options_(options) {}

void ShaftDwellDetector::Reset() {
  window_.clear();
}

std::optional<ShaftDwell> ShaftDwellDetector::Add(const TimedPose& pose) {
  if (!pose.ok()) {
    window_.clear();
    return std::nullopt;
  }
  const Sample sample{pose.timestamp_s, pose.transform.translation(),
                      -pose.transform.linear().col(2).normalized()};
  // A still period containing the new sample cannot reach back past a sample more than twice a
  // tolerance away from it: drop everything up to the last such sample.
  for (std::size_t i = window_.size(); i-- > 0;) {
    if ((window_[i].tip - sample.tip).norm() > 2 * options_.tip_tolerance_mm ||
        AngleDeg(window_[i].shaft, sample.shaft) > 2 * options_.shaft_tolerance_deg) {
      window_.erase(window_.begin(), window_.begin() + static_cast<std::ptrdiff_t>(i) + 1);
      break;
    }
  }
  window_.push_back(sample);
  // Keep one dwell time of history.
  while (window_.size() > 1 && sample.time_s - window_[1].time_s >= options_.dwell_time_s) {
    window_.pop_front();
  }
  std::optional<ShaftDwell> dwell = Evaluate();
  if (dwell) window_.clear();
  return dwell;
}

std::optional<ShaftDwell> ShaftDwellDetector::Evaluate() const {
  if (static_cast<int>(window_.size()) < options_.min_samples) return std::nullopt;
  if (window_.back().time_s - window_.front().time_s < options_.dwell_time_s) return std::nullopt;
  ShaftDwell dwell;
  Eigen::Vector3d tip_sum = Eigen::Vector3d::Zero(), shaft_sum = Eigen::Vector3d::Zero();
  for (const Sample& s : window_) {
    tip_sum += s.tip;
    shaft_sum += s.shaft;
  }
  const double n = static_cast<double>(window_.size());
  dwell.tip = tip_sum / n;
  dwell.shaft = shaft_sum.normalized();
  double tip_sq = 0, shaft_sq = 0;
  for (const Sample& s : window_) {
    const double d = (s.tip - dwell.tip).norm();
    const double a = AngleDeg(s.shaft, dwell.shaft);
    if (d > options_.tip_tolerance_mm || a > options_.shaft_tolerance_deg) return std::nullopt;
    tip_sq += d * d;
    shaft_sq += a * a;
  }
  dwell.time_s = window_.back().time_s;
  dwell.samples = static_cast<int>(window_.size());
  dwell.tip_rms_mm = std::sqrt(tip_sq / n);
  dwell.shaft_rms_deg = std::sqrt(shaft_sq / n);
  return dwell;
}

}  // namespace ostnav::verify
