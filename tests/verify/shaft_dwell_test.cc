// The through-hole dwell detector (verify/shaft_dwell.h): a still stylus is one dwell, a moving
// or rocking one none.
#include "verify/shaft_dwell.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <random>

namespace ostnav::verify {
namespace {

constexpr double kRateHz = 60;

// StylusTipToReference with the tip at `tip` and -Z along `shaft`.
TimedPose TipPose(double t, const Eigen::Vector3d& tip, const Eigen::Vector3d& shaft) {
  TimedPose pose;
  pose.timestamp_s = t;
  pose.status = PoseStatus::kOk;
  pose.transform.linear() =
      Eigen::Quaterniond::FromTwoVectors(-Eigen::Vector3d::UnitZ(), shaft.normalized())
          .toRotationMatrix();
  pose.transform.translation() = tip;
  return pose;
}

TEST(ShaftDwellDetector, AStillStylusIsOneDwellWithItsMeanShaft) {
  ShaftDwellDetector detector;  // 1 s
  std::mt19937 random(3);
  std::normal_distribution<double> noise(0, 0.1);  // mm at the tip, about 0.04 deg on the shaft
  const Eigen::Vector3d tip(10, 20, 30), shaft = Eigen::Vector3d(0.1, 0.2, 1).normalized();
  int dwells = 0;
  ShaftDwell found;
  for (int i = 0; i < 1.5 * kRateHz; ++i) {
    const Eigen::Vector3d jitter(noise(random), noise(random), noise(random));
    const Eigen::Vector3d tilt(noise(random), noise(random), noise(random));
    if (auto dwell = detector.Add(TipPose(i / kRateHz, tip + jitter, shaft + 0.007 * tilt))) {
      found = *dwell;
      ++dwells;
    }
  }
  ASSERT_EQ(dwells, 1);  // held 1.5 s: one dwell, the window starting over after it
  EXPECT_LT((found.tip - tip).norm(), 0.1);
  EXPECT_LT(std::acos(std::min(1.0, found.shaft.dot(shaft))) * 180 / M_PI, 0.05);
  EXPECT_GE(found.samples, 60);
  EXPECT_GT(found.tip_rms_mm, 0);
}

TEST(ShaftDwellDetector, AMovingRockingOrUnseenStylusIsNoDwell) {
  ShaftDwellDetector detector;
  const Eigen::Vector3d tip(0, 0, 0), shaft = Eigen::Vector3d::UnitZ();
  for (int i = 0; i < 3 * kRateHz; ++i) {  // sliding 10 mm/s
    const double t = i / kRateHz;
    EXPECT_FALSE(detector.Add(TipPose(t, tip + Eigen::Vector3d(10 * t, 0, 0), shaft)));
  }
  for (int i = 0; i < 3 * kRateHz; ++i) {  // the tip still, the shaft rocking 10 degrees
    const double t = 3 + i / kRateHz;
    const Eigen::Vector3d rocked =
        Eigen::AngleAxisd(10 * M_PI / 180 * std::sin(2 * M_PI * t), Eigen::Vector3d::UnitX()) *
        shaft;
    EXPECT_FALSE(detector.Add(TipPose(t, tip, rocked)));
  }
  for (int i = 0; i < 3 * kRateHz; ++i) {  // still, but missing every half second
    const double t = 6 + i / kRateHz;
    TimedPose pose = TipPose(t, tip, shaft);
    if (i % 30 == 29) pose.status = PoseStatus::kMissing;
    EXPECT_FALSE(detector.Add(pose));
  }
}

}  // namespace
}  // namespace ostnav::verify
