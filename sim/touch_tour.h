#pragma once
// A technician going round holes with a stylus, as a scripted motion of the virtual operating
// room (sim/motion.h): for each stop in turn the tip goes into a point (a hole) along the
// stop's shaft direction, stays there for the stop's dwell time while the shaft rocks (a
// hands-free landmark, calibration/landmark_detector.h) or stays still (a stylus in a through
// hole, verify/shaft_dwell.h), and comes out along the shaft again to go to the next stop.
// The live verification test drives `ostnav-verify --live` with it (issue 9).
//
// The shaft in the tool frame is the line from the tip to the tool's origin (the marker frame),
// as a pivot calibration sees it (calibration/axis_calibration.h, TipToToolFromPivot); the tool
// is turned so that this line lies along the stop's shaft (the smallest turn from the tool's
// own orientation). Everything is a pure function of t: the truth of every instant is exact.
//
// Timeline: the tool waits `start_s` above the first stop (lifted by `lift_mm` + 30 mm along its
// shaft, still: too far from any hole to count as a touch), then for each stop: move_s to go (out
// of the previous stop, across, and in), dwell_s in the stop. With `loop` the tour starts over
// after the last stop (from the first move); without, the tool stays in the last stop. The first
// move goes down from the waiting pose.

#include "sim/motion.h"

#include <Eigen/Core>

#include <memory>
#include <vector>

namespace ostnav::sim {

struct TourStop {
  Eigen::Vector3d tip_in_tracker = Eigen::Vector3d::Zero();
  Eigen::Vector3d shaft_in_tracker = Eigen::Vector3d::UnitZ();  // from the tip to the markers
  double dwell_s = 1.0;
  double rock_deg = 0;  // 0: still; otherwise the shaft rocks this far either way, twice
};

struct TourTiming {
  double start_s = 0;   // waiting above the first stop
  double move_s = 0.5;  // from one stop to the next
  double lift_mm = 10;  // out of a hole along its shaft before moving across
  bool loop = false;
};

// Throws std::invalid_argument for no stops, a zero shaft, a tip at the tool origin, negative
// times or a non-positive move time.
std::unique_ptr<Motion> MakeTouchTour(std::vector<TourStop> stops,
                                      const Eigen::Vector3d& tip_in_tool, TourTiming timing);

}  // namespace ostnav::sim
