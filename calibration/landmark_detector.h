#pragma once
// Hands-free landmark collection: a calibrated stylus whose tip rests in a divot while its shaft
// pivots is taken as one landmark, so the technician needs no pedal and no keyboard (PLUS's
// vtkIGSIOLandmarkDetectionAlgo, with its defaults: the tip within 1.5 mm for 1 s while the shaft
// sweeps at least 30 mm, landmarks at least 15 mm apart).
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
#include <vector>

namespace ostnav::calibration {

struct LandmarkDetectorOptions {
  double detection_time_s = 1.0;     // how long the tip must stay put
  double tip_tolerance_mm = 1.5;     // every tip within this of the window's mean tip
  double min_shaft_sweep_mm = 30.0;  // the stylus origin must move at least this (it pivots)
  double min_landmark_separation_mm = 15.0;  // from every landmark found before
  int min_samples = 10;                      // in the window (20 Hz x 1 s in PLUS is 20)
};

struct Landmark {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // tip in the poses' reference frame
  double time_s = 0;                                   // the last sample's time
  int samples = 0;                                     // in the still window
  double tip_rms_mm = 0;                               // spread of the tips about the position
  double shaft_sweep_mm = 0;                           // how far the stylus origin moved
};

class LandmarkDetector {
 public:
  explicit LandmarkDetector(const Eigen::Vector3d& tip_in_stylus_mm,
                            LandmarkDetectorOptions options = {});

  // Feeds one StylusToReference pose. Returns a landmark once the tip has stayed within the
  // tolerance for the detection time while the shaft swept enough, far enough from every earlier
  // landmark; the window then starts over, so holding still yields one landmark, not many.
  // A pose that is not OK ends the window (the tip was not seen all the time).
  std::optional<Landmark> Add(const TimedPose& stylus_to_reference);

  const std::vector<Landmark>& landmarks() const { return landmarks_; }
  // Forgets the landmarks found (the separation rule then starts afresh) and the window.
  void Reset();

 private:
  struct Sample {
    double time_s;
    Eigen::Vector3d tip;     // tip in the reference frame
    Eigen::Vector3d origin;  // stylus origin (marker frame) in the reference frame
  };
  std::optional<Landmark> Evaluate() const;

  Eigen::Vector3d tip_in_stylus_;
  LandmarkDetectorOptions options_;
  std::deque<Sample> window_;
  std::vector<Landmark> landmarks_;
};

}  // namespace ostnav::calibration
