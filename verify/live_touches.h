#pragma once
// A live accuracy-block session (issue 9, "live with a real tracker"): which taper holes the
// technician touches, in which order, and how each touch becomes a distance error.
//
// The stylus is calibrated and the block registered before the session (ReferenceToImage, the
// image frame being the block frame of preop/accuracy_block.h). Each touch arrives as a
// hands-free landmark (calibration/landmark_detector.h): the tip held still in a hole while the
// shaft rocks, in the patient reference frame. The touch is mapped into the block frame with the
// registration and paired with a planned hole:
//  - the nearest planned hole not yet touched, when it is within `gate_mm` (the technician may
//    take the holes in another order than asked);
//  - otherwise the hole that was asked for, with its (large) error and a flag: a registration or
//    calibration that is off by more than the gate must show up in the report, not vanish.
//
//   const std::vector<int> ids = PlanLiveHoles(block, 20);
//   LiveTouches touches(block, ids, reference_to_image);
//   for each landmark: const LiveTouch t = touches.Add(landmark_in_reference);
//   WriteAccuracyReport(folder, touches.Measurements(), context);

#include "core/rigid_transform.h"
#include "preop/accuracy_block.h"
#include "verify/error_statistics.h"

#include <Eigen/Core>

#include <optional>
#include <vector>

namespace ostnav::verify {

// `count` target holes of the S1 plan (verify/s1_plan.h), taken region by region in turn (1, 2,
// ..., 9, 1, ...) so a short session still covers the whole block, each at least
// `min_separation_mm` from every hole chosen before: the landmark detector keeps landmarks 15 mm
// apart, so closer holes could not both be touched. Throws std::invalid_argument when count < 1
// or the block cannot give that many holes so far apart (the message says how many it can).
std::vector<int> PlanLiveHoles(const preop::AccuracyBlock& block, int count,
                               double min_separation_mm = 16.0);

// One touch, as LiveTouches::Add paired it.
struct LiveTouch {
  int hole_id = 0;                                         // the hole it is counted for
  int asked_hole_id = 0;                                   // the hole that was asked for
  Eigen::Vector3d tip_in_image = Eigen::Vector3d::Zero();  // the landmark in the block frame
  double error_mm = 0;                                     // |tip_in_image - the hole's tip point|
  bool within_gate = true;  // false: no planned hole within the gate, counted for the asked one
};

class LiveTouches {
 public:
  // `hole_ids`: the plan, in the order the holes are asked for (taper holes of `block`).
  // `tip_radius_mm`: the ball of the probe's tip; a ball seated in a taper hole has its centre
  // at position + axis * r / sin(half angle), which is where the tip is expected (0: a point tip
  // reaches the apex). Throws std::invalid_argument for an empty plan, a hole that is not a taper
  // hole of the block, or a gate that is not positive.
  LiveTouches(const preop::AccuracyBlock& block, std::vector<int> hole_ids,
              const Rigid3& reference_to_image, double gate_mm = 5.0, double tip_radius_mm = 0);

  // The next hole to touch (the first of the plan not touched yet); nullopt when all are.
  std::optional<int> Next() const;
  // Pairs one landmark (the tip in the reference frame). Throws std::logic_error when every hole
  // is touched already.
  LiveTouch Add(const Eigen::Vector3d& tip_in_reference);

  // Where the tip is expected in `hole`, block frame.
  Eigen::Vector3d ExpectedTip(int hole_id) const;

  const std::vector<LiveTouch>& touches() const { return touches_; }  // in the order taken
  const std::vector<int>& plan() const { return plan_; }
  std::vector<int> Untouched() const;  // in plan order
  // The distance errors so far (the running statistics of the session).
  ErrorStatistics Running() const;
  // One measurement per touched hole, in plan order (for verify/accuracy_report.h).
  std::vector<HoleMeasurement> Measurements() const;

 private:
  const preop::AccuracyBlock& block_;
  std::vector<int> plan_;
  Rigid3 reference_to_image_;
  double gate_mm_;
  double tip_radius_mm_;
  std::vector<bool> touched_;  // per plan entry
  std::vector<LiveTouch> touches_;
};

}  // namespace ostnav::verify
