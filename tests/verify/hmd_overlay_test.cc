// The HMD's share of the error: the overlay error of a target through a calibrated eye, against
// closed forms (the true matrix draws every target where it is; a matrix shifted by 10 pixels
// misses by 10 pixels, which is 10 * depth / focal length mm at the target), and the simulated
// SPAAM sessions of both eyes: exact alignments give no error, a surgeon pointing with 2 px of
// noise stays under DESIGN.md's 2 mm at arm's length, and a registration error adds to what the
// surgeon sees but not to the eye calibration's share.
#include "verify/hmd_overlay.h"
#include "calibration/spaam_session.h"
#include "core/rigid_transform.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace ostnav::verify {
namespace {

SimulatedEye Eye(double cx = 652.0) {
  SimulatedEye eye;
  eye.K << 1750.0, 0.8, cx, 0, 1748.0, 355.0, 0, 0, 1;
  eye.hmd_to_eye =
      FromRotationVector(Eigen::Vector3d(1.65, 0.15, -0.08), Eigen::Vector3d(-31.0, 12.0, 78.0));
  return eye;
}

SimulatedEye RightOf(const SimulatedEye& left) {
  SimulatedEye eye = left;
  eye.K(0, 2) = 628.0;
  eye.hmd_to_eye.translation() -= Eigen::Vector3d(63, 0, 0);
  return eye;
}

// Targets 400-500 mm in front of the left eye, spread over the middle of its view.
std::vector<Eigen::Vector3d> Targets(const SimulatedEye& eye, int count, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(300, 1000), v(150, 570), depth(400, 500);
  std::vector<Eigen::Vector3d> targets;
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector3d in_eye =
        depth(rng) * (eye.K.inverse() * Eigen::Vector3d(u(rng), v(rng), 1));
    targets.push_back(eye.hmd_to_eye.inverse(Eigen::Isometry) * in_eye);
  }
  return targets;
}

TEST(HmdOverlay, TheTrueMatrixDrawsEveryTargetWhereItIs) {
  const SimulatedEye eye = Eye();
  for (const Eigen::Vector3d& target : Targets(eye, 20, 1)) {
    const OverlayError e = OverlayErrorOf(eye, eye.Matrix(), target, target);
    EXPECT_NEAR(e.px, 0, 1e-9);
    EXPECT_NEAR(e.mm, 0, 1e-9);
    EXPECT_GT(e.depth_mm, 399);
    EXPECT_LT(e.depth_mm, 501);
  }
}

TEST(HmdOverlay, APixelShiftIsThatManyPixelsAndDepthOverFocalMillimetres) {
  const SimulatedEye eye = Eye();
  const SimulatedEye shifted = Eye(662.0);  // the display's centre 10 px to the right
  for (const Eigen::Vector3d& target : Targets(eye, 20, 2)) {
    const OverlayError e = OverlayErrorOf(eye, shifted.Matrix(), target, target);
    EXPECT_NEAR(e.px, 10, 1e-6);
    // Along u only: x in the eye frame moves by depth * 10 / fx.
    EXPECT_NEAR(e.mm, e.depth_mm * 10 / 1750.0, 1e-6);
  }
}

TEST(HmdOverlay, ATargetBehindTheEyeIsAnInfiniteError) {
  const SimulatedEye eye = Eye();
  const Eigen::Vector3d behind =
      eye.hmd_to_eye.inverse(Eigen::Isometry) * Eigen::Vector3d(0, 0, -100);
  EXPECT_TRUE(std::isinf(OverlayErrorOf(eye, eye.Matrix(), behind, behind).mm));
}

TEST(HmdOverlay, ExactAlignmentsGiveNoOverlayError) {
  const SimulatedEye left = Eye(), right = RightOf(left);
  const auto targets = Targets(left, 30, 3);
  HmdOverlayOptions options;
  options.user = {0.0, 0.1, 0.0};
  const HmdOverlay overlay = SimulateHmdOverlay(left, right, targets, targets, options);
  EXPECT_LT(overlay.eye_calibration.mm.max, 1e-6);
  EXPECT_LT(overlay.as_seen.px.max, 1e-5);
  EXPECT_EQ(overlay.eye_calibration.mm.count, 60);  // both eyes
  EXPECT_EQ(overlay.left.used_alignments, 20);
}

TEST(HmdOverlay, PointingNoiseStaysUnderTwoMillimetresAtArmsLength) {
  const SimulatedEye left = Eye(), right = RightOf(left);
  const auto targets = Targets(left, 50, 4);
  HmdOverlayOptions options;
  options.user = {2.0, 0.1, 0.25 / std::sqrt(3.0)};
  options.seed = 5;
  const HmdOverlay overlay = SimulateHmdOverlay(left, right, targets, targets, options);
  std::cout << "[ measured ] SPAAM overlay at " << overlay.eye_calibration.mean_depth_mm
            << " mm: mean " << overlay.eye_calibration.mm.mean << " mm (max "
            << overlay.eye_calibration.mm.max << "), " << overlay.eye_calibration.px.mean
            << " px\n";
  EXPECT_GT(overlay.eye_calibration.mm.mean, 0.02);  // the noise is there
  EXPECT_LT(overlay.eye_calibration.mm.mean, 2.0);
  EXPECT_LT(overlay.eye_calibration.px.mean, 8.0);
  // The same calibrations, nothing else wrong: what the surgeon sees is the eye's share.
  EXPECT_DOUBLE_EQ(overlay.as_seen.mm.mean, overlay.eye_calibration.mm.mean);
}

TEST(HmdOverlay, ARegistrationErrorAddsToWhatTheSurgeonSeesOnly) {
  const SimulatedEye left = Eye(), right = RightOf(left);
  const auto targets = Targets(left, 30, 6);
  // The system believes every target 1.5 mm off, across the left eye's view (its x axis).
  const Eigen::Vector3d off = left.hmd_to_eye.linear().transpose() * Eigen::Vector3d(1.5, 0, 0);
  std::vector<Eigen::Vector3d> believed;
  for (const Eigen::Vector3d& t : targets) believed.push_back(t + off);
  HmdOverlayOptions options;
  options.user = {0.0, 0.1, 0.0};
  const HmdOverlay overlay = SimulateHmdOverlay(left, right, targets, believed, options);
  EXPECT_LT(overlay.eye_calibration.mm.max, 1e-6);
  // Perpendicular to the left eye's view: 1.5 mm exactly; the right eye sees it 63 mm aside,
  // nearly perpendicular too.
  EXPECT_NEAR(overlay.as_seen.mm.mean, 1.5, 0.05);
  EXPECT_THROW(SimulateHmdOverlay(left, right, targets, {}, options), std::invalid_argument);
}

}  // namespace
}  // namespace ostnav::verify
