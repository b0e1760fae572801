#pragma once
// Scripted motions of a tool in the virtual operating room: where the tool is (ToolToTracker) at
// any time t (seconds since the scenario started). Every motion is a pure function of t, so a
// scenario replays identically and ground truth is exact.

#include "core/rigid_transform.h"

#include <memory>
#include <vector>

namespace ostnav::sim {

class Motion {
 public:
  virtual ~Motion() = default;
  virtual Rigid3 ToolToTracker(double t) const = 0;
};

// Stays at one pose.
std::unique_ptr<Motion> MakeStatic(const Rigid3& tool_to_tracker);

// Pivoting about a divot as a technician does for pivot calibration: the tip (tip_in_tool) stays
// at pivot_in_tracker while the shaft circles a cone of cone_half_angle_deg about the central
// orientation, once per period_s, and spins about the shaft by up to spin_deg.
std::unique_ptr<Motion> MakePivot(const Rigid3& central_tool_to_tracker,
                                  const Eigen::Vector3d& tip_in_tool, double cone_half_angle_deg,
                                  double period_s, double spin_deg = 0);

// Spinning about the shaft with the tip in a divot (axis calibration): the tool turns by up to
// spin_deg about the line through the tip along `shaft_in_tool`.
std::unique_ptr<Motion> MakeSpin(const Rigid3& central_tool_to_tracker,
                                 const Eigen::Vector3d& tip_in_tool,
                                 const Eigen::Vector3d& shaft_in_tool, double spin_deg,
                                 double period_s);

// Back and forth between two poses (smooth at the ends), once each way per period_s.
std::unique_ptr<Motion> MakeSweep(const Rigid3& from, const Rigid3& to, double period_s);

// Touches each point (tracker frame) with the tip: moves for move_s, holds still for dwell_s,
// keeping `orientation_in_tracker`. After the last point it stays there.
std::unique_ptr<Motion> MakeTouchPoints(const std::vector<Eigen::Vector3d>& points_in_tracker,
                                        const Eigen::Vector3d& tip_in_tool,
                                        const Eigen::Matrix3d& orientation_in_tracker,
                                        double move_s, double dwell_s);

// One motion after another, as a scripted session: phase k runs its motion on its own clock
// (from 0 when the phase starts) for duration_s; the last phase goes on after its duration.
struct MotionPhase {
  double duration_s = 0;
  std::shared_ptr<const Motion> motion;
};
std::unique_ptr<Motion> MakePhases(std::vector<MotionPhase> phases);

// A head wearing an HMD: small smooth random motion (a sum of sinusoids between 0.1 and 1 Hz
// with seeded random phases) about a base pose, with RMS amplitudes in mm and degrees.
std::unique_ptr<Motion> MakeHeadLike(const Rigid3& base_tool_to_tracker, double amplitude_mm,
                                     double amplitude_deg, unsigned seed);

// Follows recorded poses (timestamps in s, increasing), interpolated (slerp and linear); before
// the first and after the last sample it holds them.
std::unique_ptr<Motion> MakeRecorded(std::vector<double> times_s, std::vector<Rigid3> poses);

// Interpolates between two rigid transforms: rotation by slerp, translation linearly; s in [0,1].
Rigid3 Interpolate(const Rigid3& a, const Rigid3& b, double s);

}  // namespace ostnav::sim
