// Axis (spin) calibration and the tip frame, against synthetic ground truth (seeded noise).
#include "calibration/axis_calibration.h"

#include "core/refused_input.h"
#include "core/rigid_transform.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace ostnav::calibration {
namespace {

// The stylus of pivot_calibration_test.cc: tip at (12.5, -4, -158) in the tool frame, with the
// shaft not through the tool origin (the markers sit beside the shaft), so the shaft direction
// differs from the tip-to-origin direction by a few degrees.
const Eigen::Vector3d kTipInTool(12.5, -4.0, -158.0);
const Eigen::Vector3d kShaftInTool = Eigen::Vector3d(-4.5, 12.0, 158.0).normalized();  // to markers

struct SpinSimulation {
  int pose_count = 200;           // about 3 s at 60 Hz
  double spin_deg = 180;          // total turn about the shaft, from start to end
  double hand_wobble_rad = 0;     // the shaft's own direction wanders (per axis, reference frame)
  double rotation_noise_rad = 0;  // tracker rotation noise (per axis, tool frame)
  std::uint32_t seed = 21;
};

std::vector<TimedPose> SimulateSpin(const SpinSimulation& s) {
  std::mt19937 random(s.seed);
  std::normal_distribution<double> wobble(0, s.hand_wobble_rad);
  std::normal_distribution<double> noise(0, s.rotation_noise_rad);
  std::uniform_real_distribution<double> jitter(-0.3, 0.3);
  const Eigen::Matrix3d base = FromRotationVector(Eigen::Vector3d(0.3, -2.2, 0.4)).linear();
  std::vector<TimedPose> poses;
  for (int i = 0; i < s.pose_count; ++i) {
    // Monotonic turn with some jitter in the hand's pace; the first and last poses are exact.
    const double pace = (i == 0 || i == s.pose_count - 1) ? i : i + jitter(random);
    const double spin = RadiansFromDegrees(s.spin_deg) * pace / (s.pose_count - 1);
    TimedPose pose;
    pose.status = PoseStatus::kOk;
    pose.timestamp_s = i / 60.0;
    const Eigen::Vector3d hand(wobble(random), wobble(random), wobble(random));
    const Eigen::Vector3d tracker(noise(random), noise(random), noise(random));
    pose.transform.linear() = FromRotationVector(hand).linear() * base *
                              FromRotationVector(spin * kShaftInTool).linear() *
                              FromRotationVector(tracker).linear();
    // The tip stays in a divot: the translation follows from the rotation.
    pose.transform.translation() =
        Eigen::Vector3d(40, -25, -1200) - pose.transform.linear() * kTipInTool;
    poses.push_back(pose);
  }
  return poses;
}

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return DegreesFromRadians(std::atan2(a.cross(b).norm(), a.dot(b)));
}

template <typename Function>
std::string RefusalMessage(Function&& function) {
  try {
    function();
  } catch (const RefusedInput& refused) {
    return refused.what();
  }
  return "(not refused)";
}

TEST(AxisCalibration, NoiseFreeSpinGivesTheShaftExactly) {
  const AxisResult r = CalibrateAxis(SimulateSpin({}));
  // The sign of a spin axis is arbitrary; compare lines.
  EXPECT_LT(std::abs(std::abs(r.shaft_in_tool.dot(kShaftInTool)) - 1), 1e-12);
  EXPECT_LT(r.wobble_rms_deg, 1e-6);
  EXPECT_NEAR(r.spin_range_deg, 180.0, 1e-6);
  EXPECT_EQ(r.usable_count, 200);
  EXPECT_EQ(r.wobble_deg.size(), 200u);
}

// 200 poses over a half turn, tracker rotation noise 0.086 deg per axis (Vicra-like for a tool
// with markers about 50 mm apart) and a hand that lets the shaft wander by 0.3 deg per axis.
TEST(AxisCalibration, RecoversTheShaftWithinTwoTenthsOfADegreeUnderRealisticNoise) {
  SpinSimulation s;
  s.rotation_noise_rad = 0.0015;
  s.hand_wobble_rad = RadiansFromDegrees(0.3);
  const AxisResult r = CalibrateAxis(SimulateSpin(s));
  const Eigen::Vector3d shaft = ShaftTowardsMarkers(r.shaft_in_tool, kTipInTool);
  RecordProperty("axis_error_deg", std::to_string(AngleDeg(shaft, kShaftInTool)));
  RecordProperty("wobble_rms_deg", std::to_string(r.wobble_rms_deg));
  EXPECT_LT(AngleDeg(shaft, kShaftInTool), 0.2);
  EXPECT_GT(r.wobble_rms_deg, 0.2);  // the wobble is measured, not hidden
  EXPECT_LT(r.wobble_rms_deg, 1.0);
  EXPECT_NEAR(r.spin_range_deg, 180.0, 2.0);
}

TEST(AxisCalibration, SpinRangeIsUnwrappedPastAFullTurn) {
  SpinSimulation s;
  s.spin_deg = 400;
  EXPECT_NEAR(CalibrateAxis(SimulateSpin(s)).spin_range_deg, 400.0, 1e-6);
}

TEST(AxisCalibration, RefusesTooLittleSpin) {
  SpinSimulation s;
  s.spin_deg = 10;
  const std::string message = RefusalMessage([&] { CalibrateAxis(SimulateSpin(s)); });
  EXPECT_NE(message.find("turned only 10"), std::string::npos) << message;
}

TEST(AxisCalibration, RefusesRotationNotAboutACommonAxis) {
  SpinSimulation s;
  s.hand_wobble_rad = RadiansFromDegrees(5);  // the shaft tilts as in a pivot, not a spin
  const std::string message = RefusalMessage([&] { CalibrateAxis(SimulateSpin(s)); });
  EXPECT_NE(message.find("do not share a common axis"), std::string::npos) << message;
}

TEST(AxisCalibration, RefusesTooFewPosesAndCountsSkipped) {
  SpinSimulation s;
  s.pose_count = 12;
  std::vector<TimedPose> poses = SimulateSpin(s);
  for (int k : {1, 4, 9}) poses[k].status = PoseStatus::kMissing;
  const std::string message = RefusalMessage([&] { CalibrateAxis(poses); });
  EXPECT_NE(message.find("9 usable (OK) poses of 12"), std::string::npos) << message;

  AxisOptions options;
  options.min_usable_poses = 9;
  const AxisResult r = CalibrateAxis(poses, options);
  EXPECT_EQ(r.skipped_count, 3);
  EXPECT_EQ(r.usable_count, 9);
  EXPECT_EQ(r.pose_index[1], 2u);
}

TEST(AxisCalibration, RefusesNanInAnOkPose) {
  std::vector<TimedPose> poses = SimulateSpin({});
  poses[13].transform.linear()(0, 0) = std::numeric_limits<double>::quiet_NaN();
  const std::string message = RefusalMessage([&] { CalibrateAxis(poses); });
  EXPECT_NE(message.find("pose 13 is marked OK but has a number that is not finite"),
            std::string::npos)
      << message;
}

TEST(ShaftTowardsMarkers, PointsFromTheTipTowardsTheToolOrigin) {
  EXPECT_LT((ShaftTowardsMarkers(-kShaftInTool, kTipInTool) - kShaftInTool).norm(), 1e-15);
  EXPECT_LT((ShaftTowardsMarkers(kShaftInTool, kTipInTool) - kShaftInTool).norm(), 1e-15);
  EXPECT_GT(ShaftTowardsMarkers(-kShaftInTool, kTipInTool).dot(-kTipInTool), 0);
}

TEST(ShaftTowardsMarkers, RefusesAShaftPerpendicularToTheTip) {
  const std::string message =
      RefusalMessage([&] { ShaftTowardsMarkers(Eigen::Vector3d::UnitX(), kTipInTool); });
  EXPECT_NE(message.find("sign is ambiguous"), std::string::npos) << message;
  EXPECT_THROW(TipToToolFromPivot(Eigen::Vector3d(0.2, 0.1, -0.3)), RefusedInput);
}

void ExpectRotation(const Rigid3& t) {
  EXPECT_LT((t.linear().transpose() * t.linear() - Eigen::Matrix3d::Identity()).norm(), 1e-14);
  EXPECT_NEAR(t.linear().determinant(), 1.0, 1e-14);
}

// PLUS's StylusTipToStylus: origin at the tip, -Z from the tip to the marker origin, X along the
// marker X axis made perpendicular to Z.
TEST(TipFrame, FromPivotFollowsPlusDefinition) {
  const Rigid3 tip_to_tool = TipToToolFromPivot(kTipInTool);
  ExpectRotation(tip_to_tool);
  EXPECT_EQ(tip_to_tool.translation(), kTipInTool);
  const Eigen::Vector3d z = tip_to_tool.linear().col(2);
  const Eigen::Vector3d x = tip_to_tool.linear().col(0);
  // -Z is the unit vector from the tip to the tool origin.
  EXPECT_LT((-z - (Eigen::Vector3d::Zero() - kTipInTool).normalized()).norm(), 1e-15);
  // X is the tool X axis minus its Z component, normalised.
  const Eigen::Vector3d expected_x =
      (Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitX().dot(z) * z).normalized();
  EXPECT_LT((x - expected_x).norm(), 1e-15);
  // The tool origin is on the tip frame's -Z axis at the tip's distance.
  const Eigen::Vector3d origin_in_tip =
      tip_to_tool.inverse(Eigen::Isometry) * Eigen::Vector3d::Zero();
  EXPECT_LT((origin_in_tip - Eigen::Vector3d(0, 0, -kTipInTool.norm())).norm(), 1e-12);
}

TEST(TipFrame, UsesTheToolYAxisWhenTheShaftIsWithin20DegreesOfX) {
  // The tip at 15 degrees from the tool X axis: X cannot follow the tool X axis.
  const Eigen::Vector3d tip =
      150 * Eigen::Vector3d(std::cos(RadiansFromDegrees(15)), std::sin(RadiansFromDegrees(15)), 0);
  const Rigid3 tip_to_tool = TipToToolFromPivot(tip);
  ExpectRotation(tip_to_tool);
  const Eigen::Vector3d z = tip_to_tool.linear().col(2);
  const Eigen::Vector3d expected_x =
      (Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitY().dot(z) * z).normalized();
  EXPECT_LT((tip_to_tool.linear().col(0) - expected_x).norm(), 1e-15);
  // At 25 degrees the tool X axis is used again.
  const Eigen::Vector3d tip_25 =
      150 * Eigen::Vector3d(std::cos(RadiansFromDegrees(25)), std::sin(RadiansFromDegrees(25)), 0);
  EXPECT_NEAR(TipToToolFromPivot(tip_25).linear().col(0).dot(Eigen::Vector3d::UnitZ()), 0, 1e-15);
  EXPECT_GT(TipToToolFromPivot(tip_25).linear().col(0).dot(Eigen::Vector3d::UnitX()), 0.4);
}

TEST(TipFrame, FromPivotAndAxisPutsMinusZAlongTheShaftTowardsTheMarkers) {
  // The spin gives the axis with either sign; the tip decides.
  for (double sign : {1.0, -1.0}) {
    const Rigid3 tip_to_tool = TipToToolFromPivotAndAxis(kTipInTool, sign * kShaftInTool);
    ExpectRotation(tip_to_tool);
    EXPECT_LT((-tip_to_tool.linear().col(2) - kShaftInTool).norm(), 1e-15);
    EXPECT_EQ(tip_to_tool.translation(), kTipInTool);
  }
  // With a shaft through the tool origin both constructions agree.
  const Rigid3 from_pivot = TipToToolFromPivot(kTipInTool);
  const Rigid3 from_both = TipToToolFromPivotAndAxis(kTipInTool, kTipInTool.normalized());
  EXPECT_LT((from_pivot.matrix() - from_both.matrix()).norm(), 1e-14);
}

// Spin calibration then the tip frame: the frame's -Z is the true shaft within 0.2 degrees.
TEST(TipFrame, FromSpinCalibrationMatchesTheTrueShaft) {
  SpinSimulation s;
  s.rotation_noise_rad = 0.0015;
  s.hand_wobble_rad = RadiansFromDegrees(0.3);
  s.seed = 99;
  const AxisResult axis = CalibrateAxis(SimulateSpin(s));
  const Rigid3 tip_to_tool = TipToToolFromPivotAndAxis(kTipInTool, axis.shaft_in_tool);
  EXPECT_LT(AngleDeg(-tip_to_tool.linear().col(2), kShaftInTool), 0.2);
}

}  // namespace
}  // namespace ostnav::calibration
