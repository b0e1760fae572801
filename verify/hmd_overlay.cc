#include "verify/hmd_overlay.h"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace ostnav::verify {

OverlayError OverlayErrorOf(const SimulatedEye& eye, const SpaamMatrix& drawn_with,
                            const Eigen::Vector3d& target_in_hmd,
                            const Eigen::Vector3d& believed_in_hmd) {
  constexpr double kInfinity = std::numeric_limits<double>::infinity();
  const Eigen::Vector3d target_in_eye = eye.hmd_to_eye * target_in_hmd;
  const Eigen::Vector3d drawn_h = drawn_with * believed_in_hmd.homogeneous();
  OverlayError e;
  e.depth_mm = target_in_eye.z();
  if (target_in_eye.z() <= 0 || drawn_h.z() <= 0) {
    e.mm = e.px = kInfinity;
    return e;
  }
  const Eigen::Vector2d drawn = drawn_h.hnormalized();
  const Eigen::Vector2d seen = (eye.K * target_in_eye).hnormalized();
  e.px = (drawn - seen).norm();
  // The true eye sees the drawn pixel along a ray; its point at the target's depth.
  const Eigen::Vector3d on_ray = target_in_eye.z() * (eye.K.inverse() * drawn.homogeneous());
  e.mm = (on_ray - target_in_eye).norm();
  return e;
}

OverlayStatistics SummarizeOverlay(const std::vector<OverlayError>& errors) {
  std::vector<double> mm, px;
  double depth = 0;
  for (const OverlayError& e : errors) {
    mm.push_back(e.mm);
    px.push_back(e.px);
    depth += e.depth_mm;
  }
  OverlayStatistics s;
  s.mm = Summarize(mm);
  s.px = Summarize(px);
  s.mean_depth_mm = errors.empty() ? 0.0 : depth / errors.size();
  return s;
}

namespace {

SpaamResult CalibrateEye(const char* name, const SimulatedEye& eye,
                         const HmdOverlayOptions& options, unsigned seed) {
  SpaamSession session(name, options.session);
  SimulatedSpaamUser user(eye, options.user, seed);
  while (const auto target = session.CurrentTarget()) session.Accept(user.Align(*target));
  return session.Solve();
}

}  // namespace

HmdOverlay SimulateHmdOverlay(const SimulatedEye& left_eye, const SimulatedEye& right_eye,
                              const std::vector<Eigen::Vector3d>& targets_in_hmd,
                              const std::vector<Eigen::Vector3d>& believed_in_hmd,
                              const HmdOverlayOptions& options) {
  if (targets_in_hmd.size() != believed_in_hmd.size()) {
    throw std::invalid_argument("SimulateHmdOverlay: one believed position per target is needed");
  }
  HmdOverlay overlay;
  // Different seeds per eye: the user's pointing errors of the two sessions are independent.
  overlay.left = CalibrateEye("left", left_eye, options, options.seed * 2 + 1);
  overlay.right = CalibrateEye("right", right_eye, options, options.seed * 2 + 2);
  std::vector<OverlayError> alone, seen;
  for (std::size_t i = 0; i < targets_in_hmd.size(); ++i) {
    for (const auto& [eye, result] :
         {std::pair{&left_eye, &overlay.left}, std::pair{&right_eye, &overlay.right}}) {
      alone.push_back(OverlayErrorOf(*eye, result->matrix, targets_in_hmd[i], targets_in_hmd[i]));
      seen.push_back(OverlayErrorOf(*eye, result->matrix, targets_in_hmd[i], believed_in_hmd[i]));
    }
  }
  overlay.eye_calibration = SummarizeOverlay(alone);
  overlay.as_seen = SummarizeOverlay(seen);
  return overlay;
}

}  // namespace ostnav::verify
