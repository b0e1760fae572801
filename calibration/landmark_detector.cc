#include "calibration/landmark_detector.h"

#include <algorithm>
#include <cmath>

namespace ostnav::calibration {

LandmarkDetector::LandmarkDetector(const Eigen::Vector3d& tip_in_stylus_mm,
                                   LandmarkDetectorOptions options)
    : tip_in_stylus_(tip_in_stylus_mm), options_(options) {}

void LandmarkDetector::Reset() {
  window_.clear();
  landmarks_.clear();
}

std::optional<Landmark> LandmarkDetector::Add(const TimedPose& stylus_to_reference) {
  if (!stylus_to_reference.ok() || !stylus_to_reference.transform.matrix().allFinite()) {
    window_.clear();
    return std::nullopt;
  }
  const Rigid3& pose = stylus_to_reference.transform;
  const Sample sample{stylus_to_reference.timestamp_s, pose * tip_in_stylus_, pose.translation()};
  if (!window_.empty() && sample.time_s <= window_.back().time_s) return std::nullopt;

  // A still period containing the new sample cannot reach back past a tip more than twice the
  // tolerance away from it: drop everything up to the last such sample.
  for (std::size_t i = window_.size(); i-- > 0;) {
    if ((window_[i].tip - sample.tip).norm() > 2 * options_.tip_tolerance_mm) {
      window_.erase(window_.begin(), window_.begin() + static_cast<std::ptrdiff_t>(i) + 1);
      break;
    }
  }
  window_.push_back(sample);
  // Keep one detection time of history.
  while (window_.size() > 1 && sample.time_s - window_[1].time_s >= options_.detection_time_s) {
    window_.pop_front();
  }

  std::optional<Landmark> landmark = Evaluate();
  if (landmark) {
    landmarks_.push_back(*landmark);
    window_.clear();
  }
  return landmark;
}

std::optional<Landmark> LandmarkDetector::Evaluate() const {
  if (static_cast<int>(window_.size()) < options_.min_samples) return std::nullopt;
  if (window_.back().time_s - window_.front().time_s < options_.detection_time_s) {
    return std::nullopt;
  }
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Sample& s : window_) mean += s.tip;
  mean /= static_cast<double>(window_.size());
  double sum_squared = 0;
  for (const Sample& s : window_) {
    const double d = (s.tip - mean).norm();
    if (d > options_.tip_tolerance_mm) return std::nullopt;
    sum_squared += d * d;
  }
  // The shaft sweep: the largest distance between stylus origins in the window.
  double sweep = 0;
  for (std::size_t i = 0; i < window_.size(); ++i) {
    for (std::size_t j = i + 1; j < window_.size(); ++j) {
      sweep = std::max(sweep, (window_[i].origin - window_[j].origin).norm());
    }
  }
  if (sweep < options_.min_shaft_sweep_mm) return std::nullopt;
  for (const Landmark& earlier : landmarks_) {
    if ((earlier.position - mean).norm() < options_.min_landmark_separation_mm) {
      return std::nullopt;
    }
  }
  Landmark landmark;
  landmark.position = mean;
  landmark.time_s = window_.back().time_s;
  landmark.samples = static_cast<int>(window_.size());
  landmark.tip_rms_mm = std::sqrt(sum_squared / static_cast<double>(window_.size()));
  landmark.shaft_sweep_mm = sweep;
  return landmark;
}

}  // namespace ostnav::calibration
