#pragma once
// Hands-free through-hole measurement: the stylus slid into a through hole and held still there
// (tip and shaft both still) for a moment is taken as one dwell, so the technician needs no pedal
// and no keyboard. The rocking rule of hands-free landmarks (calibration/landmark_detector.h)
// cannot serve here: in a through hole the shaft cannot pivot, and its direction is what is
// measured.
//
//   ShaftDwellDetector detector;
//   for each streamed StylusTipToReference (OK or not):
//     if (auto dwell = detector.Add(stylus_tip_to_reference)) Measure(dwell->shaft);
//
// The poses are of the calibrated tip frame (PLUS's StylusTipToStylus convention,
// calibration/axis_calibration.h): origin at the tip, -Z along the shaft towards the markers.
// Everything is in the poses' reference frame.

#include "core/timed_pose.h"

#include <Eigen/Core>

#include <deque>
#include <optional>

namespace ostnav::verify {

struct ShaftDwellOptions {
  double dwell_time_s = 1.0;         // how long the stylus must stay put
  double tip_tolerance_mm = 1.5;     // every tip within this of the window's mean tip
  double shaft_tolerance_deg = 1.5;  // every shaft within this of the window's mean shaft
  int min_samples = 10;              // in the window
};

struct ShaftDwell {
  Eigen::Vector3d tip = Eigen::Vector3d::Zero();     // mean tip, reference frame
  Eigen::Vector3d shaft = Eigen::Vector3d::UnitZ();  // mean unit shaft (tip towards markers)
  double time_s = 0;                                 // the last sample's time
  int samples = 0;
  double tip_rms_mm = 0;     // spread of the tips about the mean
  double shaft_rms_deg = 0;  // spread of the shafts about the mean
};

class ShaftDwellDetector {
 public:
  explicit ShaftDwellDetector(ShaftDwellOptions options = {});

  // Feeds one StylusTipToReference pose. Returns a dwell once tip and shaft have stayed within
  // their tolerances for the dwell time; the window then starts over. A pose that is not OK ends
  // the window (the stylus was not seen all the time).
  std::optional<ShaftDwell> Add(const TimedPose& stylus_tip_to_reference);
  void Reset();

 private:
  struct Sample {
    double time_s;
    Eigen::Vector3d tip;
    Eigen::Vector3d shaft;
  };
  std::optional<ShaftDwell> Evaluate() const;

  ShaftDwellOptions options_;
  std::deque<Sample> window_;
};

}  // namespace ostnav::verify
