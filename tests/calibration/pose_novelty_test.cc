#include "calibration/pose_novelty.h"

#include "core/rigid_transform.h"

#include <gtest/gtest.h>

#include <cmath>

namespace ostnav::calibration {
namespace {

TimedPose Pose(double angle_deg, double x_mm, PoseStatus status = PoseStatus::kOk) {
  TimedPose pose;
  pose.transform = FromRotationVector(Eigen::Vector3d(0, 0, angle_deg * M_PI / 180),
                                      Eigen::Vector3d(x_mm, 0, 0));
  pose.status = status;
  return pose;
}

TEST(PoseNoveltyFilter, NeedsBothMovementAndTurn) {
  PoseNoveltyFilter filter;                    // 3 mm and 5 degrees
  EXPECT_TRUE(filter.Accept(Pose(0, 0)));      // the first
  EXPECT_FALSE(filter.Accept(Pose(0, 0)));     // the same again
  EXPECT_FALSE(filter.Accept(Pose(10, 2.9)));  // turned, moved too little
  EXPECT_FALSE(filter.Accept(Pose(4.9, 10)));  // moved, turned too little
  EXPECT_TRUE(filter.Accept(Pose(5.1, 3.1)));
  // Measured from the last accepted pose, not the last seen one.
  EXPECT_FALSE(filter.Accept(Pose(9, 5)));
  EXPECT_TRUE(filter.Accept(Pose(10.2, 6.2)));
  EXPECT_EQ(filter.accepted(), 3);
  EXPECT_EQ(filter.rejected(), 4);
}

TEST(PoseNoveltyFilter, NeverAcceptsAPoseThatIsNotOk) {
  PoseNoveltyFilter filter;
  EXPECT_FALSE(filter.Accept(Pose(0, 0, PoseStatus::kMissing)));
  EXPECT_TRUE(filter.Accept(Pose(0, 0)));
  EXPECT_FALSE(filter.Accept(Pose(90, 100, PoseStatus::kOutOfVolume)));
  filter.Reset();
  EXPECT_EQ(filter.accepted(), 0);
  EXPECT_TRUE(filter.Accept(Pose(0, 0)));
}

}  // namespace
}  // namespace ostnav::calibration
