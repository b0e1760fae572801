// The live session's holes and how touches are paired with them (verify/live_touches.h).
#include "verify/live_touches.h"

#include "verify/s1_plan.h"

#include <gtest/gtest.h>

#include <set>
#include <stdexcept>

namespace ostnav::verify {
namespace {

// A registration that is not the identity: the landmarks are in the reference frame.
Rigid3 ReferenceToImage() {
  return FromRotationVector(Eigen::Vector3d(0.3, -0.2, 1.1), Eigen::Vector3d(40, -25, 300));
}

Eigen::Vector3d InReference(const Eigen::Vector3d& in_image) {
  return ReferenceToImage().inverse() * in_image;
}

TEST(PlanLiveHoles, SpreadsOverTheRegionsFarEnoughApart) {
  const preop::AccuracyBlock block = preop::DesignAccuracyBlock(1);
  const std::vector<int> plan = PlanLiveHoles(block, 30);
  ASSERT_EQ(plan.size(), 30u);
  std::set<int> regions_of_first_nine;
  for (std::size_t i = 0; i < 9; ++i) regions_of_first_nine.insert(HoleById(block, plan[i]).region);
  EXPECT_EQ(regions_of_first_nine.size(), 9u);  // a short session covers the whole block
  for (std::size_t i = 0; i < plan.size(); ++i) {
    EXPECT_EQ(HoleById(block, plan[i]).kind, preop::HoleKind::kTaper);
    for (std::size_t j = 0; j < i; ++j) {
      EXPECT_GE(
          (HoleById(block, plan[i]).position_mm - HoleById(block, plan[j]).position_mm).norm(),
          16.0);
    }
  }
  EXPECT_THROW(PlanLiveHoles(block, 0), std::invalid_argument);
  EXPECT_THROW(PlanLiveHoles(block, 100), std::invalid_argument);  // not 16 mm apart
}

TEST(LiveTouches, PairsTouchesInAnyOrderAndMeasuresTheirError) {
  const preop::AccuracyBlock block = preop::DesignAccuracyBlock(1);
  const std::vector<int> plan = PlanLiveHoles(block, 4);
  LiveTouches touches(block, plan, ReferenceToImage());
  EXPECT_EQ(touches.Next(), plan[0]);
  // The second hole touched first, 0.3 mm off: counted for it, the first still asked for.
  const Eigen::Vector3d off(0.3, 0, 0);
  const LiveTouch a = touches.Add(InReference(HoleById(block, plan[1]).position_mm + off));
  EXPECT_EQ(a.hole_id, plan[1]);
  EXPECT_EQ(a.asked_hole_id, plan[0]);
  EXPECT_TRUE(a.within_gate);
  EXPECT_NEAR(a.error_mm, 0.3, 1e-9);
  EXPECT_EQ(touches.Next(), plan[0]);
  // Far from every hole (a wrong registration): counted for the hole asked for, flagged.
  const LiveTouch b =
      touches.Add(InReference(HoleById(block, plan[0]).position_mm + Eigen::Vector3d(0, 0, 8)));
  EXPECT_EQ(b.hole_id, plan[0]);
  EXPECT_FALSE(b.within_gate);
  EXPECT_NEAR(b.error_mm, 8.0, 1e-9);
  touches.Add(InReference(HoleById(block, plan[2]).position_mm));
  EXPECT_EQ(touches.Untouched(), std::vector<int>{plan[3]});
  const ErrorStatistics running = touches.Running();
  EXPECT_EQ(running.count, 3);
  EXPECT_NEAR(running.max, 8.0, 1e-9);
  // The measurements in plan order, with the holes' regions and positions.
  const std::vector<HoleMeasurement> m = touches.Measurements();
  ASSERT_EQ(m.size(), 3u);
  EXPECT_EQ(m[0].hole_id, plan[0]);
  EXPECT_EQ(m[1].hole_id, plan[1]);
  EXPECT_EQ(m[1].region, HoleById(block, plan[1]).region);
  EXPECT_NEAR(m[1].x_mm, HoleById(block, plan[1]).position_mm.x(), 1e-12);
  touches.Add(InReference(HoleById(block, plan[3]).position_mm));
  EXPECT_FALSE(touches.Next());
  EXPECT_THROW(touches.Add(Eigen::Vector3d::Zero()), std::logic_error);
}

TEST(LiveTouches, ABallTipIsExpectedAboveTheApex) {
  const preop::AccuracyBlock block = preop::DesignAccuracyBlock(1);
  const std::vector<int> plan = PlanLiveHoles(block, 1);
  const preop::BlockHole& hole = HoleById(block, plan[0]);
  const double radius_mm = 1.0;
  LiveTouches touches(block, plan, ReferenceToImage(), 5.0, radius_mm);
  const Eigen::Vector3d centre =
      hole.position_mm + hole.axis * radius_mm / std::sin(block.taper_half_angle_rad);
  EXPECT_NEAR((touches.ExpectedTip(plan[0]) - centre).norm(), 0, 1e-12);
  EXPECT_NEAR(touches.Add(InReference(centre)).error_mm, 0, 1e-9);
}

TEST(LiveTouches, RefusesABadPlan) {
  const preop::AccuracyBlock block = preop::DesignAccuracyBlock(1);
  EXPECT_THROW(LiveTouches(block, {}, Rigid3::Identity()), std::invalid_argument);
  const int through = PlanS1Session(block).axis_hole_ids.front();
  EXPECT_THROW(LiveTouches(block, {through}, Rigid3::Identity()), std::invalid_argument);
  EXPECT_THROW(LiveTouches(block, {99999}, Rigid3::Identity()), std::out_of_range);
  EXPECT_THROW(LiveTouches(block, PlanLiveHoles(block, 2), Rigid3::Identity(), 0.0),
               std::invalid_argument);
}

}  // namespace
}  // namespace ostnav::verify
