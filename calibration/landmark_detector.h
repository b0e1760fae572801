#pragma once
// Hands-free landmark collection: a calibrated stylus whose tip rests in a divot while its shaft
// pivots is taken as one landmark, so the technician needs no pedal and no keyboard. Two rules
// say when the tip rests:
//
//  - kPlus, PLUS's vtkIGSIOLandmarkDetectionAlgo with its defaults: every tip of the last 1 s
//    within 1.5 mm of their mean. Sound when the tip jitters far less than 1.5 mm; at a Vicra's
//    0.25 mm marker noise the tip, 158 mm from the markers, jitters about 0.7 mm per axis and
//    some tip of nearly every second strays past 1.5 mm, so the rule seldom fires.
//  - kFiltered: a window of tips judged by its mean instead of its worst tip: the mean's standard
//    error (how well the window locates the tip) and the tip's drift over the window (the travel
//    of a least-squares line through the tips against time: a tip sliding in or out of a divot)
//    must both be under their limits, and no tip may jump farther than a loose guard. Noise
//    averages out of both, so it fires at 0.25 mm noise, and it refuses a tip sliding at 2 mm/s,
//    which PLUS's rule takes when the noise is low (its 2 mm stays within 1.5 mm of the mean).
//    FilteredLandmarkOptions() gives its limits (and its 1.2 s window).
//
// Both then want the shaft to sweep at least 30 mm (it pivots: a tip merely held still is not
// taken) and landmarks at least 15 mm apart.
//
//   LandmarkDetector detector(tip_in_stylus);            // StylusTipToStylus translation
//   for each frame:  // StylusToReference, OK or not
//     if (auto landmark = detector.Add(stylus_to_reference)) points.push_back(landmark->position);
//
// Everything is in the reference frame of the poses fed (the patient reference, normally): a
// landmark is where the tip was, as the mean of the tip positions over the still window.

#include "core/timed_pose.h"

#include <Eigen/Core>

#include <deque>
#include <optional>
#include <string_view>
#include <vector>

namespace ostnav::calibration {

enum class LandmarkRule {
  kPlus,      // every tip within tip_tolerance_mm of the window's mean
  kFiltered,  // the window's mean: its standard error and the tip's drift under limits
};
// "plus", "filtered"
const char* ToString(LandmarkRule rule);
std::optional<LandmarkRule> LandmarkRuleFromString(std::string_view text);

struct LandmarkDetectorOptions {
  LandmarkRule rule = LandmarkRule::kPlus;
  double detection_time_s = 1.0;  // how long the tip must stay put
  // kPlus: every tip within this of the window's mean tip.
  double tip_tolerance_mm = 1.5;
  // kFiltered: the standard error of the window's mean tip (3D: sqrt(trace(covariance) / n)),
  // the tip's travel over the window along the least-squares line through the tips against time,
  // and a guard against jumps: every tip within filtered_tip_tolerance_mm of the mean.
  double max_standard_error_mm = 0.5;
  double max_drift_mm = 1.0;
  double filtered_tip_tolerance_mm = 5.0;
  double min_shaft_sweep_mm = 30.0;  // the stylus origin must move at least this (it pivots)
  double min_landmark_separation_mm = 15.0;  // from every landmark found before
  int min_samples = 10;                      // in the window (20 Hz x 1 s in PLUS is 20)
};

// The filtered rule with its limits for a Vicra-like tracker (20 Hz, 0.25 mm marker noise):
// a 1.2 s window (1 s at 20 Hz cannot tell a still tip from one sliding at 2 mm/s: the drift
// measured over it has a standard error of about 0.5 mm per axis), the mean's standard error
// under 0.5 mm and a drift under 1 mm (0.8 mm/s). Measured in tests/calibration/
// landmark_filtered_test.cc: a still tip rocked in a divot is taken within 1.5 s (1.1 s on
// average, 99 of 100 touches), a tip sliding at 2 mm/s for 5 s in 2 of 100 slides.
LandmarkDetectorOptions FilteredLandmarkOptions();

struct Landmark {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // tip in the poses' reference frame
  double time_s = 0;                                   // the last sample's time
  int samples = 0;                                     // in the still window
  double tip_rms_mm = 0;                               // spread of the tips about the position
  double standard_error_mm = 0;                        // of the position (the window's mean)
  double drift_mm = 0;                                 // the tip's travel over the window
  double shaft_sweep_mm = 0;                           // how far the stylus origin moved
};

class LandmarkDetector {
 public:
  explicit LandmarkDetector(const Eigen::Vector3d& tip_in_stylus_mm,
                            LandmarkDetectorOptions options = {});

  // Feeds one StylusToReference pose. Returns a landmark once the tip has stayed put (by the
  // rule) for the detection time while the shaft swept enough, far enough from every earlier
  // landmark; the window then starts over, so holding still yields one landmark, not many.
  // A pose that is not OK ends the window (the tip was not seen all the time).
  std::optional<Landmark> Add(const TimedPose& stylus_to_reference);

  const std::vector<Landmark>& landmarks() const { return landmarks_; }
  const LandmarkDetectorOptions& options() const { return options_; }
  // Forgets the landmarks found (the separation rule then starts afresh) and the window.
  void Reset();

 private:
  struct Sample {
    double time_s;
    Eigen::Vector3d tip;     // tip in the reference frame
    Eigen::Vector3d origin;  // stylus origin (marker frame) in the reference frame
  };
  std::optional<Landmark> Evaluate() const;
  // The farthest a tip of a still window may be from its mean, by the rule.
  double TipTolerance() const;

  Eigen::Vector3d tip_in_stylus_;
  LandmarkDetectorOptions options_;
  std::deque<Sample> window_;
  std::vector<Landmark> landmarks_;
};

}  // namespace ostnav::calibration
