// The live session's plan and how each still stylus is judged (verify/live_touches.h).
#include "verify/live_touches.h"

#include "verify/s1_plan.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <set>
#include <stdexcept>

namespace ostnav::verify {
namespace {

// A registration that is not the identity: the still styluses are in the reference frame.
Rigid3 ReferenceToImage() {
  return FromRotationVector(Eigen::Vector3d(0.3, -0.2, 1.1), Eigen::Vector3d(40, -25, 300));
}

Eigen::Vector3d InReference(const Eigen::Vector3d& in_image) {
  return ReferenceToImage().inverse() * in_image;
}

Eigen::Vector3d DirectionInReference(const Eigen::Vector3d& in_image) {
  return ReferenceToImage().linear().transpose() * in_image;
}

TEST(PlanLiveSession, IsTheWholeS1PlanOrARegionByRegionSubset) {
  const preop::AccuracyBlock block = preop::DesignAccuracyBlock(1);
  const S1Plan s1 = PlanS1Session(block);
  const LivePlan full = PlanLiveSession(block, 100, 30);
  EXPECT_EQ(std::set<int>(full.target_hole_ids.begin(), full.target_hole_ids.end()),
            std::set<int>(s1.target_hole_ids.begin(), s1.target_hole_ids.end()));
  EXPECT_EQ(std::set<int>(full.axis_hole_ids.begin(), full.axis_hole_ids.end()),
            std::set<int>(s1.axis_hole_ids.begin(), s1.axis_hole_ids.end()));
  EXPECT_EQ(full.target_hole_ids.size(), 100u);
  EXPECT_EQ(full.axis_hole_ids.size(), 30u);

  const LivePlan some = PlanLiveSession(block, 20, 8);
  ASSERT_EQ(some.target_hole_ids.size(), 20u);
  ASSERT_EQ(some.axis_hole_ids.size(), 8u);
  std::set<int> first_nine, through_regions;
  for (std::size_t i = 0; i < 9; ++i)
    first_nine.insert(HoleById(block, some.target_hole_ids[i]).region);
  for (int id : some.axis_hole_ids) {
    EXPECT_EQ(HoleById(block, id).kind, preop::HoleKind::kThrough);
    through_regions.insert(HoleById(block, id).region);
  }
  EXPECT_EQ(first_nine.size(), 9u);       // a short session covers the whole block
  EXPECT_EQ(through_regions.size(), 8u);  // the 8 regions that have through holes

  EXPECT_THROW(PlanLiveSession(block, 0, 0), std::invalid_argument);
  EXPECT_THROW(PlanLiveSession(block, 101, 0), std::invalid_argument);
  EXPECT_THROW(PlanLiveSession(block, 5, 31), std::invalid_argument);
  EXPECT_THROW(PlanLiveSession(block, -1, 3), std::invalid_argument);
}

TEST(LiveTouches, CountsTheAskedHoleAndSaysWhenTheTipIsInAnother) {
  const preop::AccuracyBlock block = preop::DesignAccuracyBlock(1);
  const LivePlan plan = PlanLiveSession(block, 3, 0);
  LiveTouches touches(block, plan, ReferenceToImage());
  const int first = plan.target_hole_ids[0], second = plan.target_hole_ids[1];
  EXPECT_EQ(touches.Next(), first);
  // The tip still in the second hole while the first is asked: not counted, the hole named.
  const LiveTouch wrong = touches.Add(InReference(HoleById(block, second).position_mm));
  EXPECT_EQ(wrong.outcome, TouchOutcome::kNearOtherHole);
  EXPECT_EQ(wrong.hole_id, second);
  EXPECT_EQ(wrong.asked_hole_id, first);
  EXPECT_FALSE(wrong.counted());
  EXPECT_EQ(touches.Next(), first);
  // Held on there: the same dwell, ignored.
  EXPECT_EQ(
      touches.Add(InReference(HoleById(block, second).position_mm + Eigen::Vector3d(0.5, 0, 0)))
          .outcome,
      TouchOutcome::kRepeat);
  // In the asked hole, 0.3 mm off: counted with its error.
  const LiveTouch right =
      touches.Add(InReference(HoleById(block, first).position_mm + Eigen::Vector3d(0.3, 0, 0)));
  EXPECT_EQ(right.outcome, TouchOutcome::kCounted);
  EXPECT_EQ(right.hole_id, first);
  EXPECT_NEAR(right.error_mm, 0.3, 1e-9);
  EXPECT_TRUE(std::isnan(right.angle_error_deg));
  EXPECT_EQ(touches.Next(), second);
  // 8 mm above the asked hole, no hole within the gate (a wrong registration): counted, flagged.
  const LiveTouch far =
      touches.Add(InReference(HoleById(block, second).position_mm + Eigen::Vector3d(0, 0, 8)));
  EXPECT_EQ(far.outcome, TouchOutcome::kCountedFar);
  EXPECT_NEAR(far.error_mm, 8.0, 1e-9);
  EXPECT_EQ(touches.far_count(), 1);
  // 60 mm above the block: the stylus lies elsewhere, ignored.
  const int third = plan.target_hole_ids[2];
  const LiveTouch away =
      touches.Add(InReference(HoleById(block, third).position_mm + Eigen::Vector3d(0, 0, 60)));
  EXPECT_EQ(away.outcome, TouchOutcome::kNearNoHole);
  EXPECT_EQ(touches.Next(), third);
  touches.Add(InReference(HoleById(block, third).position_mm));
  EXPECT_FALSE(touches.Next());
  EXPECT_THROW(touches.Add(Eigen::Vector3d::Zero()), std::logic_error);
  const ErrorStatistics running = touches.RunningDistance();
  EXPECT_EQ(running.count, 3);
  EXPECT_NEAR(running.max, 8.0, 1e-9);
  EXPECT_EQ(touches.RunningAngle().count, 0);
  const std::vector<HoleMeasurement> m = touches.Measurements();
  ASSERT_EQ(m.size(), 3u);
  EXPECT_EQ(m[0].hole_id, first);
  EXPECT_EQ(m[1].region, HoleById(block, second).region);
  EXPECT_NEAR(m[1].x_mm, HoleById(block, second).position_mm.x(), 1e-12);
}

// A through hole: the shaft against the hole's axis, in the block frame.
TEST(LiveTouches, MeasuresTheAngleInAThroughHole) {
  const preop::AccuracyBlock block = preop::DesignAccuracyBlock(1);
  const LivePlan plan = PlanLiveSession(block, 1, 2);
  LiveTouches touches(block, plan, ReferenceToImage());
  touches.Add(InReference(HoleById(block, plan.target_hole_ids[0]).position_mm));
  const preop::BlockHole& hole = HoleById(block, plan.axis_hole_ids[0]);
  EXPECT_EQ(touches.Next(), hole.id);
  // The tip 6 mm down the hole, the shaft 0.7 degrees off its axis.
  const Eigen::Vector3d tip = hole.position_mm - 6 * hole.axis;
  const Eigen::Vector3d shaft =
      Eigen::AngleAxisd(0.7 * M_PI / 180, hole.axis.unitOrthogonal()) * hole.axis;
  EXPECT_NEAR(touches.DistanceToHole(tip, hole.id), 0, 1e-9);
  const LiveTouch t = touches.Add(InReference(tip), DirectionInReference(shaft));
  EXPECT_EQ(t.outcome, TouchOutcome::kCounted);
  EXPECT_EQ(t.kind, preop::HoleKind::kThrough);
  EXPECT_NEAR(t.angle_error_deg, 0.7, 1e-9);
  EXPECT_TRUE(std::isnan(t.error_mm));
  EXPECT_NEAR(touches.RunningAngle().mean, 0.7, 1e-9);
  EXPECT_EQ(touches.Untouched(), std::vector<int>{plan.axis_hole_ids[1]});
  const std::vector<HoleMeasurement> m = touches.Measurements();
  ASSERT_EQ(m.size(), 2u);
  EXPECT_NEAR(m[1].angle_error_deg, 0.7, 1e-9);
  EXPECT_TRUE(std::isnan(m[1].distance_error_mm));
}

TEST(LiveTouches, ABallTipIsExpectedAboveTheApex) {
  const preop::AccuracyBlock block = preop::DesignAccuracyBlock(1);
  const LivePlan plan = PlanLiveSession(block, 1, 0);
  const preop::BlockHole& hole = HoleById(block, plan.target_hole_ids[0]);
  LiveTouchOptions options;
  options.tip_radius_mm = 1.0;
  LiveTouches touches(block, plan, ReferenceToImage(), options);
  const Eigen::Vector3d centre =
      hole.position_mm + hole.axis * 1.0 / std::sin(block.taper_half_angle_rad);
  EXPECT_NEAR((touches.ExpectedTip(hole.id) - centre).norm(), 0, 1e-12);
  EXPECT_NEAR(touches.Add(InReference(centre)).error_mm, 0, 1e-9);
}

TEST(LiveTouches, RefusesABadPlan) {
  const preop::AccuracyBlock block = preop::DesignAccuracyBlock(1);
  const S1Plan s1 = PlanS1Session(block);
  EXPECT_THROW(LiveTouches(block, {}, Rigid3::Identity()), std::invalid_argument);
  EXPECT_THROW(LiveTouches(block, {{s1.axis_hole_ids[0]}, {}}, Rigid3::Identity()),
               std::invalid_argument);  // a through hole as a target
  EXPECT_THROW(LiveTouches(block, {{}, {s1.target_hole_ids[0]}}, Rigid3::Identity()),
               std::invalid_argument);  // a taper hole as a through hole
  EXPECT_THROW(
      LiveTouches(block, {{s1.target_hole_ids[0], s1.target_hole_ids[0]}, {}}, Rigid3::Identity()),
      std::invalid_argument);
  EXPECT_THROW(LiveTouches(block, {{99999}, {}}, Rigid3::Identity()), std::out_of_range);
  LiveTouchOptions bad;
  bad.gate_mm = 0;
  EXPECT_THROW(LiveTouches(block, PlanLiveSession(block, 2, 0), Rigid3::Identity(), bad),
               std::invalid_argument);
  bad.gate_mm = 10;
  bad.far_gate_mm = 5;
  EXPECT_THROW(LiveTouches(block, PlanLiveSession(block, 2, 0), Rigid3::Identity(), bad),
               std::invalid_argument);
}

}  // namespace
}  // namespace ostnav::verify
