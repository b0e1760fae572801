#include "calibration/landmark_detector.h"

#include <algorithm>
#include <cmath>

namespace ostnav::calibration {

const char* ToString(LandmarkRule rule) {
  return rule == LandmarkRule::kFiltered ? "filtered" : "plus";
}

std::optional<LandmarkRule> LandmarkRuleFromString(std::string_view text) {
  if (text == "plus") return LandmarkRule::kPlus;
  if (text == "filtered") return LandmarkRule::kFiltered;
  return std::nullopt;
}

LandmarkDetectorOptions FilteredLandmarkOptions() {
  LandmarkDetectorOptions options;
  options.rule = LandmarkRule::kFiltered;
  options.detection_time_s = 1.2;
  options.max_standard_error_mm = 0.5;
  options.max_drift_mm = 1.0;
  return options;
}

LandmarkDetector::LandmarkDetector(const Eigen::Vector3d& tip_in_stylus_mm,
                                   LandmarkDetectorOptions options)
    : tip_in_stylus_(tip_in_stylus_mm), options_(options) {}

void LandmarkDetector::Reset() {
  window_.clear();
  landmarks_.clear();
}

double LandmarkDetector::TipTolerance() const {
  return options_.rule == LandmarkRule::kFiltered ? options_.filtered_tip_tolerance_mm
                                                  : options_.tip_tolerance_mm;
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
    if ((window_[i].tip - sample.tip).norm() > 2 * TipTolerance()) {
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
  const double span_s = window_.back().time_s - window_.front().time_s;
  if (span_s < options_.detection_time_s) return std::nullopt;
  const double n = static_cast<double>(window_.size());
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  double mean_time_s = 0;
  for (const Sample& s : window_) {
    mean += s.tip;
    mean_time_s += s.time_s;
  }
  mean /= n;
  mean_time_s /= n;
  double sum_squared = 0;
  Eigen::Vector3d time_moment = Eigen::Vector3d::Zero();  // sum (t - mean t)(tip - mean)
  double time_squared = 0;                                // sum (t - mean t)^2
  for (const Sample& s : window_) {
    const double d = (s.tip - mean).norm();
    if (d > TipTolerance()) return std::nullopt;
    sum_squared += d * d;
    time_moment += (s.time_s - mean_time_s) * (s.tip - mean);
    time_squared += (s.time_s - mean_time_s) * (s.time_s - mean_time_s);
  }
  // The filtered rule: the mean located well enough, and the tip not sliding (the slope of the
  // least-squares line through the tips, times the window's span).
  const double standard_error_mm = n > 1 ? std::sqrt(sum_squared / (n - 1) / n) : 0.0;
  const double drift_mm = time_squared > 0 ? (time_moment / time_squared).norm() * span_s : 0.0;
  if (options_.rule == LandmarkRule::kFiltered &&
      (standard_error_mm > options_.max_standard_error_mm || drift_mm > options_.max_drift_mm)) {
    return std::nullopt;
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
  landmark.tip_rms_mm = std::sqrt(sum_squared / n);
  landmark.standard_error_mm = standard_error_mm;
  landmark.drift_mm = drift_mm;
  landmark.shaft_sweep_mm = sweep;
  return landmark;
}

}  // namespace ostnav::calibration
