#pragma once
// A live accuracy-block session (issue 9, "live with a real tracker"): the S1 plan taken hole by
// hole as the wizard asks for them, and how each still stylus becomes an error.
//
// The stylus is pivot- and axis-calibrated and the block registered before the session
// (ReferenceToImage, the image frame being the block frame of preop/accuracy_block.h). The
// technician is asked for one hole at a time: first the target (taper) holes, where the tip is
// held still while the shaft rocks (a hands-free landmark, calibration/landmark_detector.h),
// then the through holes, where the stylus is slid in and held still (verify/shaft_dwell.h).
// Each still stylus arrives in the patient reference frame, is mapped into the block frame with
// the registration and judged against the hole asked for (in the block frame):
//  - within `gate_mm` of the asked hole (and no nearer another hole): counted for it;
//  - within `gate_mm` of another hole of the block: not counted (the technician is in the wrong
//    hole; the wizard says which one it is and which one is asked);
//  - farther from every hole but within `far_gate_mm` of the asked one: counted for it, flagged
//    (a registration or calibration off by more than the gate must show in the report, not
//    vanish);
//  - farther still: ignored (the stylus lies somewhere else).
// A still stylus within `repeat_mm` of the previous one is the same dwell going on (held longer
// than the detector's time): ignored, so one dwell is judged once.
// Distance to a taper hole: to where the tip is expected in it (its apex, or a ball tip's centre
// above it). Distance to a through hole: to the segment of its axis inside the block. The
// distance error is |tip - expected tip|; the angular error the angle between the shaft (from
// the tip towards the markers, in the block frame) and the hole's axis (out of the top).
//
//   LiveTouches touches(block, PlanLiveSession(block, 100, 30), reference_to_image);
//   while (const std::optional<int> asked = touches.Next()) {
//     ... a still stylus: tip and shaft in the reference frame ...
//     const LiveTouch t = touches.Add(tip_in_reference, shaft_in_reference);
//   }
//   WriteAccuracyReport(folder, touches.Measurements(), context);

#include "core/rigid_transform.h"
#include "preop/accuracy_block.h"
#include "verify/error_statistics.h"

#include <Eigen/Core>

#include <limits>
#include <optional>
#include <vector>

namespace ostnav::verify {

// The holes of a live session, in the order they are asked for.
struct LivePlan {
  std::vector<int> target_hole_ids;  // taper holes: distance errors
  std::vector<int> axis_hole_ids;    // through holes: angular errors
};

// `targets` of the S1 plan's 100 target holes and `through` of its 30 through holes
// (verify/s1_plan.h), each taken region by region in turn (1, 2, ..., 9, 1, ...) so a short
// session still covers the whole block; 100 and 30 give the whole S1 plan. Throws
// std::invalid_argument when a count is out of range (0..100, 0..30) or both are 0.
LivePlan PlanLiveSession(const preop::AccuracyBlock& block, int targets, int through);

enum class TouchOutcome {
  kCounted,        // for the asked hole, within the gate
  kCountedFar,     // for the asked hole, farther than the gate from every hole (flagged)
  kNearOtherHole,  // not counted: within the gate of another hole (`hole_id`)
  kNearNoHole,     // ignored: farther than the far gate from the asked hole
  kRepeat,         // ignored: the previous still stylus held on
};
const char* ToString(TouchOutcome outcome);  // "counted", "counted far", ...

// One still stylus, as LiveTouches::Add judged it.
struct LiveTouch {
  TouchOutcome outcome = TouchOutcome::kCounted;
  int asked_hole_id = 0;
  // Counted: the asked hole; near another hole: that hole; otherwise the nearest hole.
  int hole_id = 0;
  preop::HoleKind kind = preop::HoleKind::kTaper;  // of the asked hole
  Eigen::Vector3d tip_in_image = Eigen::Vector3d::Zero();
  double distance_to_asked_mm = 0;  // see the distances above
  double distance_to_hole_mm = 0;   // to `hole_id`
  // Counted taper holes: |tip - expected tip|; counted through holes: the angle. NaN otherwise.
  double error_mm = std::numeric_limits<double>::quiet_NaN();
  double angle_error_deg = std::numeric_limits<double>::quiet_NaN();

  bool counted() const {
    return outcome == TouchOutcome::kCounted || outcome == TouchOutcome::kCountedFar;
  }
};

struct LiveTouchOptions {
  double gate_mm = 5.0;      // a still tip this close to a hole is in it
  double far_gate_mm = 20;   // farther from the asked hole than this (and near no hole): ignored
  double repeat_mm = 4.0;    // this close to the previous still stylus: the same dwell
  double tip_radius_mm = 0;  // a ball tip's radius (0: a point tip reaches the apex)
};

class LiveTouches {
 public:
  // Throws std::invalid_argument for an empty plan, a target that is not a taper hole, an axis
  // hole that is not a through hole, a hole planned twice, or gates that are not positive and
  // increasing (gate <= far gate); std::out_of_range for an id the block does not have.
  LiveTouches(const preop::AccuracyBlock& block, LivePlan plan, const Rigid3& reference_to_image,
              LiveTouchOptions options = {});

  // The hole asked for now: the first target not counted, then the first through hole not
  // counted; nullopt when every hole is counted.
  std::optional<int> Next() const;
  // Judges one still stylus: its tip and (for a through hole; ignored for a taper hole) its
  // unit shaft from the tip towards the markers, in the reference frame. Throws
  // std::logic_error when every hole is counted already.
  LiveTouch Add(const Eigen::Vector3d& tip_in_reference,
                const Eigen::Vector3d& shaft_in_reference = Eigen::Vector3d::UnitZ());

  // Where the tip is expected in a taper hole, block frame.
  Eigen::Vector3d ExpectedTip(int hole_id) const;
  // The distance of a point (block frame) from a hole, as defined above.
  double DistanceToHole(const Eigen::Vector3d& point_in_image, int hole_id) const;

  const preop::AccuracyBlock& block() const { return block_; }
  const LivePlan& plan() const { return plan_; }
  std::size_t planned() const { return plan_.target_hole_ids.size() + plan_.axis_hole_ids.size(); }
  const std::vector<LiveTouch>& counted() const { return counted_; }  // in the order taken
  std::vector<int> Untouched() const;                                 // in plan order
  int far_count() const;                                              // counted touches flagged far
  // The errors so far (the running statistics of the session).
  ErrorStatistics RunningDistance() const;
  ErrorStatistics RunningAngle() const;
  // One measurement per counted hole, targets then through holes, in plan order (for
  // verify/accuracy_report.h).
  std::vector<HoleMeasurement> Measurements() const;

 private:
  const preop::AccuracyBlock& block_;
  LivePlan plan_;
  std::vector<int> order_;  // targets then through holes
  Rigid3 reference_to_image_;
  LiveTouchOptions options_;
  std::vector<bool> done_;  // per entry of order_
  std::vector<LiveTouch> counted_;
  std::optional<Eigen::Vector3d> previous_tip_in_image_;
};

}  // namespace ostnav::verify
