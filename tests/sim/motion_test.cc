// Scripted motions and the tracker models of the virtual operating room.
#include "sim/motion.h"
#include "sim/tracker_model.h"

#include <gtest/gtest.h>

#include <cmath>

namespace ostnav::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

Rigid3 CentralStylus() {
  // The stylus 1 m in front of the tracker, shaft roughly along the tracker's x axis.
  return FromRotationVector(Eigen::Vector3d(0.2, -1.1, 0.3), Eigen::Vector3d(20, -30, -1000));
}

TEST(PivotMotion, TipStaysOnThePivotWhileTheShaftTurns) {
  const Eigen::Vector3d tip_in_tool(0, 0, -160);
  const Rigid3 central = CentralStylus();
  const auto motion = MakePivot(central, tip_in_tool, 25, 4.0, 30);
  const Eigen::Vector3d pivot = central * tip_in_tool;
  double max_angle = 0;
  for (double t = 0; t < 8; t += 0.05) {
    const Rigid3 pose = motion->ToolToTracker(t);
    EXPECT_LT((pose * tip_in_tool - pivot).norm(), 1e-9) << t;
    max_angle = std::max(max_angle, RotationAngleBetween(central.linear(), pose.linear()));
  }
  // The cone (25 deg) plus spin (30 deg) gives a large spread; at least the cone angle.
  EXPECT_GT(max_angle, 25 * kPi / 180 - 1e-6);
}

TEST(SpinMotion, RotatesAboutTheShaftThroughTheTip) {
  const Eigen::Vector3d tip(0, 0, -160), shaft(0, 0, 1);
  const Rigid3 central = CentralStylus();
  const auto motion = MakeSpin(central, tip, shaft, 60, 2.0);
  for (double t = 0; t < 2; t += 0.1) {
    const Rigid3 pose = motion->ToolToTracker(t);
    EXPECT_LT((pose * tip - central * tip).norm(), 1e-9);
    // Any point on the shaft stays put.
    EXPECT_LT((pose * Eigen::Vector3d(0, 0, 50) - central * Eigen::Vector3d(0, 0, 50)).norm(),
              1e-9);
  }
  // A quarter period in, the spin is at its maximum, 60 degrees.
  EXPECT_NEAR(RotationAngleBetween(central.linear(), motion->ToolToTracker(0.5).linear()),
              60 * kPi / 180, 1e-9);
}

TEST(TouchPoints, DwellsOnEachPointAndMovesBetween) {
  const std::vector<Eigen::Vector3d> points = {{0, 0, -900}, {50, 0, -900}, {50, 40, -950}};
  const Eigen::Vector3d tip(0, 0, -160);
  const auto motion = MakeTouchPoints(points, tip, Eigen::Matrix3d::Identity(), 1.0, 2.0);
  // Segment k = [3k, 3k+3): moving during the first second, dwelling during the next two.
  EXPECT_LT((motion->ToolToTracker(2.0) * tip - points[0]).norm(), 1e-9);
  EXPECT_LT((motion->ToolToTracker(4.5) * tip - points[1]).norm(), 1e-9);
  EXPECT_LT((motion->ToolToTracker(7.9) * tip - points[2]).norm(), 1e-9);
  const Eigen::Vector3d halfway = motion->ToolToTracker(3.5) * tip;
  EXPECT_LT((halfway - 0.5 * (points[0] + points[1])).norm(), 1e-9);
  EXPECT_LT((motion->ToolToTracker(100) * tip - points[2]).norm(), 1e-9);
}

TEST(HeadLike, IsSmoothBoundedAndSeeded) {
  const Rigid3 base = FromRotationVector({0, 0, 0}, {0, 0, -1000});
  const auto a = MakeHeadLike(base, 20, 5, 7);
  const auto b = MakeHeadLike(base, 20, 5, 7);
  double sum_sq = 0;
  int n = 0;
  Rigid3 previous = a->ToolToTracker(0);
  for (double t = 0; t < 60; t += 0.01, ++n) {
    const Rigid3 pose = a->ToolToTracker(t);
    EXPECT_TRUE(pose.isApprox(b->ToolToTracker(t), 1e-12));
    // At 100 Hz sampling a head moves well under 5 mm per sample.
    EXPECT_LT((pose.translation() - previous.translation()).norm(), 5.0);
    sum_sq += (pose.translation() - base.translation()).squaredNorm() / 3;
    previous = pose;
  }
  // The per-axis RMS amplitude is about the asked 20 mm (a 60 s window of low frequencies).
  EXPECT_NEAR(std::sqrt(sum_sq / n), 20, 6);
}

TEST(Recorded, InterpolatesBetweenSamplesAndHoldsAtTheEnds) {
  const Rigid3 a = FromRotationVector({0, 0, 0}, {0, 0, 0});
  const Rigid3 b = FromRotationVector({0, 0, kPi / 2}, {10, 0, 0});
  const auto motion = MakeRecorded({1.0, 2.0}, {a, b});
  EXPECT_TRUE(motion->ToolToTracker(0).isApprox(a));
  EXPECT_TRUE(motion->ToolToTracker(3).isApprox(b));
  const Rigid3 mid = motion->ToolToTracker(1.5);
  EXPECT_NEAR(mid.translation().x(), 5, 1e-12);
  EXPECT_NEAR(RotationAngleBetween(a.linear(), mid.linear()), kPi / 4, 1e-12);
  EXPECT_THROW(MakeRecorded({2.0, 1.0}, {a, b}), std::invalid_argument);
  EXPECT_THROW(MakeRecorded({}, {}), std::invalid_argument);
}

TEST(MeasurementVolume, VicraFiguresFromTheApiGuide) {
  const MeasurementVolume v = VicraModel().volume;
  EXPECT_TRUE(v.Contains({0, 0, -600}));
  EXPECT_TRUE(v.Contains({0, 0, -1330}));
  EXPECT_FALSE(v.Contains({0, 0, -550}));   // in front of the front face at -557
  EXPECT_FALSE(v.Contains({0, 0, -1340}));  // behind the deepest point at -1336
  // The back is a sphere about z = -830 of radius 506: off axis it is shallower.
  EXPECT_FALSE(v.Contains({0, 300, -1300}));
  EXPECT_TRUE(v.Contains({0, 300, -1000}));
  EXPECT_FALSE(v.Contains({0, 800, -1000}));  // far to the side
}

TEST(MeasurementVolume, SpectraPyramid) {
  const MeasurementVolume v = SpectraModel().volume;
  EXPECT_FALSE(v.Contains({0, 0, -900}));
  EXPECT_TRUE(v.Contains({0, 0, -1000}));
  EXPECT_TRUE(v.Contains({390, 560, -1532}));  // just inside the knee's 398 x 572
  EXPECT_FALSE(v.Contains({0, 580, -1532}));
  EXPECT_FALSE(v.Contains({0, 0, -2410}));
}

TEST(MeasurementVolume, ClassifiesToolsByMarkersInside) {
  const MeasurementVolume v = VicraModel().volume;
  const std::vector<Eigen::Vector3d> inside = {{0, 0, -800}, {0, 50, -800}, {0, 0, -850}};
  const std::vector<Eigen::Vector3d> straddling = {{0, 0, -560}, {0, 0, -540}, {0, 10, -545}};
  const std::vector<Eigen::Vector3d> outside = {{0, 0, -100}, {0, 10, -100}, {0, 0, -120}};
  EXPECT_EQ(ClassifyMarkers(v, inside, 3), VolumeState::kInside);
  EXPECT_EQ(ClassifyMarkers(v, straddling, 3), VolumeState::kPartiallyOutside);
  EXPECT_EQ(ClassifyMarkers(v, outside, 3), VolumeState::kOutside);
  EXPECT_THROW(TrackerModelByName("aurora"), std::invalid_argument);
  EXPECT_EQ(TrackerModelByName("vega").frame_rate_hz, 60);
}

}  // namespace
}  // namespace ostnav::sim
