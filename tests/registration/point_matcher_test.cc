// Automatic fiducial correspondence: shuffled, noisy, with an untouched fiducial; symmetric
// layouts flagged; impossible and degenerate inputs refused.
#include "registration/point_matcher.h"

#include "core/refused_input.h"
#include "core/rigid_transform.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>

namespace ostnav::registration {
namespace {

// Seven screws spread over a skull-sized region (image frame, mm).
const std::vector<Eigen::Vector3d> kFiducials = {
    {0, 0, 0}, {82, 5, -10}, {35, 71, 4}, {-20, 48, 30}, {60, 40, 55}, {15, -30, 40}, {95, 70, 20}};

TEST(PointMatcher, RecoversShuffledNoisyTouchesOfSomeFiducials) {
  const Rigid3 image_to_reference =
      FromRotationVector(Eigen::Vector3d(0.4, -1.1, 2.0), Eigen::Vector3d(-300, 120, -1500));
  std::mt19937 random(5);
  std::normal_distribution<double> fle(0.0, 0.35);
  for (int trial = 0; trial < 50; ++trial) {
    // Six of the seven touched, in a random order.
    std::vector<int> order(kFiducials.size());
    std::iota(order.begin(), order.end(), 0);
    std::shuffle(order.begin(), order.end(), random);
    order.pop_back();
    std::vector<Eigen::Vector3d> touched;
    for (int j : order) {
      touched.push_back(image_to_reference * kFiducials[static_cast<std::size_t>(j)] +
                        Eigen::Vector3d(fle(random), fle(random), fle(random)));
    }
    const PointMatch match = MatchPoints(touched, kFiducials);
    EXPECT_EQ(match.fixed_index, order) << "trial " << trial;
    EXPECT_FALSE(match.ambiguous) << match.ambiguity;
    EXPECT_LT(match.registration.fre_mm, 1.0);
    // MovingToFixed is ReferenceToImage.
    EXPECT_LT((match.registration.moving_to_fixed * image_to_reference).translation().norm(), 1.0);
  }
}

TEST(PointMatcher, FlagsASymmetricLayout) {
  // A rectangle plus its centre: turning it by 180 degrees maps it onto itself.
  const std::vector<Eigen::Vector3d> symmetric = {
      {0, 0, 0}, {80, 0, 0}, {80, 50, 0}, {0, 50, 0}, {40, 25, 20}};
  const std::vector<Eigen::Vector3d> touched = {
      {0.2, 0.1, 0}, {79.8, 0.2, 0.1}, {80.1, 49.9, -0.2}, {-0.1, 50.2, 0}, {40.2, 24.9, 20.1}};
  const PointMatch match = MatchPoints(touched, symmetric);
  EXPECT_TRUE(match.ambiguous);
  EXPECT_NE(match.ambiguity.find("symmetric"), std::string::npos) << match.ambiguity;
  EXPECT_EQ(match.runner_up_fixed_index.size(), touched.size());
}

TEST(PointMatcher, RefusesAPointThatIsNoFiducial) {
  std::vector<Eigen::Vector3d> touched(kFiducials.begin(), kFiducials.begin() + 4);
  touched[2] += Eigen::Vector3d(0, 0, 25);  // touched the skin, 25 mm off the screw
  try {
    MatchPoints(touched, kFiducials);
    FAIL() << "expected a refusal";
  } catch (const RefusedInput& refusal) {
    EXPECT_NE(std::string(refusal.what()).find("no fiducial fits collected point"),
              std::string::npos)
        << refusal.what();
  }
}

TEST(PointMatcher, RefusesTooFewOrTooManyOrNonFinitePoints) {
  EXPECT_THROW(MatchPoints({kFiducials[0], kFiducials[1]}, kFiducials), RefusedInput);
  std::vector<Eigen::Vector3d> eight = kFiducials;
  eight.push_back({1, 2, 3});
  EXPECT_THROW(MatchPoints(eight, kFiducials), RefusedInput);
  std::vector<Eigen::Vector3d> with_nan(kFiducials.begin(), kFiducials.begin() + 3);
  with_nan[1].x() = std::nan("");
  EXPECT_THROW(MatchPoints(with_nan, kFiducials), RefusedInput);
}

}  // namespace
}  // namespace ostnav::registration
