#pragma once
// The SPAAM wizard's logic, without a UI: which crosshair to show next, accepting the user's
// alignments, progress, and the solve. One session calibrates one eye.
//
//   SpaamSession session("left", options);
//   while (const auto target = session.CurrentTarget()) {
//     draw a crosshair at target->pixel; ask for the point at about target->suggested_depth_mm;
//     on confirmation: session.Accept(stylus_tip_to_tracker, hmd_to_tracker);
//   }
//   const SpaamResult result = session.Solve();   // RefusedInput with a reason if it cannot
//   SaveSpaamCalibration(path, session.Calibration(result));
//
// Also here: a simulated user for tests and `ostnav-calibrate hmd --simulate`: a pinhole eye
// rigidly fixed to the HMD frame who holds the tracked point where it appears under the
// crosshair, with pointing noise.

#include "calibration/spaam.h"
#include "core/rigid_transform.h"
#include "core/timed_pose.h"

#include <Eigen/Core>

#include <optional>
#include <random>
#include <string>
#include <vector>

namespace ostnav {

struct SpaamSessionOptions {
  int width = 1280;  // display pixels of the eye
  int height = 720;
  int alignments = 20;  // crosshair positions; at least 6
  // Crosshairs stay this fraction of the width/height away from the edges.
  double margin_fraction = 0.12;
  // Depths (mm from the eye) the user is asked to hold the point at, cycled over the targets so
  // that every depth covers the screen: spread in depth is what makes the DLT well-posed.
  std::vector<double> suggested_depths_mm = {250.0, 400.0, 550.0};
  // The stylus tip and HMD poses of one confirmation must be measured within this time.
  double max_pose_skew_s = 0.02;
  SpaamOptions solve;
};

struct SpaamTarget {
  int index = 0;
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
  double suggested_depth_mm = 0;
};

// Crosshair positions in rows over the screen (rows close to the screen's aspect, each row
// spanning the width), depths cycled. Throws RefusedInput for fewer than 6 alignments or an empty
// screen.
std::vector<SpaamTarget> SpaamTargets(const SpaamSessionOptions& options);

class SpaamSession {
 public:
  // `eye` is "left" or "right" (std::invalid_argument otherwise).
  SpaamSession(std::string eye, SpaamSessionOptions options);

  const std::vector<SpaamTarget>& targets() const { return targets_; }
  // The next crosshair to show; nullopt once every target has an alignment.
  std::optional<SpaamTarget> CurrentTarget() const;

  // Records the alignment for the current target: the tracked point in the HMD frame.
  // Throws RefusedInput if there is no current target or the point is not finite.
  void Accept(const Eigen::Vector3d& point_in_hmd);
  // The same from the live poses at the moment of confirmation: the tip position is
  // hmd_to_tracker^-1 * stylus_tip_to_tracker's origin. Refused (RefusedInput, nothing recorded)
  // if either pose is not OK or they are more than max_pose_skew_s apart.
  void Accept(const TimedPose& stylus_tip_to_tracker, const TimedPose& hmd_to_tracker);
  // Drops the last alignment (the user was not happy with it); false if there was none.
  bool Undo();
  // Redoes alignment `index` (an outlier the user took again): the new tracked point for the same
  // crosshair. Throws RefusedInput if there is no such alignment or the point is not finite.
  void Replace(int index, const Eigen::Vector3d& point_in_hmd);

  int accepted() const { return static_cast<int>(alignments_.size()); }
  int total() const { return static_cast<int>(targets_.size()); }
  double progress() const { return total() > 0 ? double(accepted()) / total() : 0.0; }
  bool CanSolve() const;  // at least the solver's minimum
  const std::vector<SpaamAlignment>& alignments() const { return alignments_; }

  // Solves from the alignments so far (RefusedInput if too few or degenerate).
  SpaamResult Solve() const;
  SpaamCalibration Calibration(const SpaamResult& result) const;

 private:
  std::string eye_;
  SpaamSessionOptions options_;
  std::vector<SpaamTarget> targets_;
  std::vector<SpaamAlignment> alignments_;
};

// A simulated user's eye: a pinhole (K upper triangular, K(2,2) = 1, pixels as in spaam.h) at
// hmd_to_eye (vision convention: x right, y down, z forward), fixed to the HMD frame.
struct SimulatedEye {
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  Rigid3 hmd_to_eye = Rigid3::Identity();

  // The true SPAAM matrix K [R | t] (third row unit, points in front have w > 0).
  SpaamMatrix Matrix() const;
};

// Holds the point where the eye sees it under the crosshair, missing by Gaussian pointing noise
// (pixels, per axis), at the suggested depth varied uniformly by +-depth_jitter_fraction, and
// reports it through a tracker with Gaussian noise (mm, per axis). Seeded: same seed, same user.
class SimulatedSpaamUser {
 public:
  struct Options {
    double pointing_noise_px = 2.0;
    double depth_jitter_fraction = 0.1;
    double tracking_noise_mm = 0.0;
  };
  SimulatedSpaamUser(SimulatedEye eye, Options options, unsigned seed);

  // The tracked point in the HMD frame at confirmation.
  Eigen::Vector3d Align(const SpaamTarget& target);

 private:
  SimulatedEye eye_;
  Options options_;
  std::mt19937 rng_;
};

}  // namespace ostnav
