// Fiducials + surface on the synthetic head: better than the fiducials alone under realistic FLE,
// and a surface that disagrees with the fiducials is flagged.
#include "registration/combined_registration.h"

#include "core/refused_input.h"

#include "tests/registration/head_case.h"
#include "tests/support/test_surfaces.h"

#include <gtest/gtest.h>

#include <iostream>
#include <random>

namespace ostnav::registration {
namespace {

using testing::Head;
using testing::TruePointsToSurface;

// Four skin fiducials in the image frame, spread around the face and the sides of the head (each
// is the closest skin point to a rough position, so they sit on the surface).
std::vector<Eigen::Vector3d> FiducialsInImage() {
  std::vector<Eigen::Vector3d> fiducials;
  for (const Eigen::Vector3d& rough : {Eigen::Vector3d(0, 95, 60), Eigen::Vector3d(70, 30, 20),
                                       Eigen::Vector3d(-70, 30, 20), Eigen::Vector3d(0, 60, -80)}) {
    fiducials.push_back(Head().tree.Closest(rough).point);
  }
  return fiducials;
}

// A deep target, where registration error matters: about the middle of the brain.
const Eigen::Vector3d kTargetInImage(0, 10, 40);

struct Trial {
  std::vector<Eigen::Vector3d> fiducials_measured;  // reference frame, with FLE
  std::vector<Eigen::Vector3d> surface_measured;    // reference frame, with noise and outliers
};

// FLE: 0.35 mm per axis (0.6 mm RMS in 3D), a realistic stylus-on-skin-marker error; surface
// points: 500, 0.25 mm per axis, 5 % outliers.
Trial MakeTrial(std::uint32_t seed,
                const Eigen::Vector3d& surface_shift = Eigen::Vector3d::Zero()) {
  const Rigid3 surface_to_points = TruePointsToSurface().inverse();
  std::mt19937 rng(seed);
  std::normal_distribution<double> fle(0, 0.35);
  Trial trial;
  for (const Eigen::Vector3d& f : FiducialsInImage()) {
    trial.fiducials_measured.push_back(surface_to_points *
                                       (f + Eigen::Vector3d(fle(rng), fle(rng), fle(rng))));
  }
  for (const Eigen::Vector3d& p :
       SampleFacePoints(Head().mesh, 500, 0.25, 0.05, seed + 100).points) {
    trial.surface_measured.push_back(surface_to_points * (p + surface_shift));
  }
  return trial;
}

double TargetError(const Rigid3& estimate) {
  const Eigen::Vector3d target_in_points = TruePointsToSurface().inverse() * kTargetInImage;
  return (estimate * target_in_points - kTargetInImage).norm();
}

TEST(CombinedRegistrationTest, SurfaceImprovesOnFiducialsAlone) {
  double paired_sum2 = 0, combined_sum2 = 0;
  int combined_better = 0;
  constexpr int kTrials = 20;
  for (std::uint32_t seed = 1; seed <= kTrials; ++seed) {
    SCOPED_TRACE(seed);
    const Trial trial = MakeTrial(seed);
    const CombinedRegistrationResult result = RegisterFiducialsAndSurface(
        trial.fiducials_measured, FiducialsInImage(), trial.surface_measured, Head().tree);
    ASSERT_TRUE(result.accepted) << result.message;
    EXPECT_TRUE(result.fiducials_within_bound) << result.message;
    const double paired = TargetError(result.paired.moving_to_fixed);
    const double combined = TargetError(result.moving_to_fixed);
    paired_sum2 += paired * paired;
    combined_sum2 += combined * combined;
    combined_better += combined < paired;
  }
  const double paired_rms = std::sqrt(paired_sum2 / kTrials);
  const double combined_rms = std::sqrt(combined_sum2 / kTrials);
  std::cout << "target error RMS over " << kTrials << " trials: fiducials alone " << paired_rms
            << " mm, fiducials + surface " << combined_rms << " mm; combined better in "
            << combined_better << "\n";
  EXPECT_LT(combined_rms, 0.7 * paired_rms);
  EXPECT_GE(combined_better, 15);
}

// The reference was bumped by 4 mm between collecting the fiducials and the surface points: the
// surface pulls the registration away from the fiducials, and that is flagged.
TEST(CombinedRegistrationTest, SurfacePullingFiducialsAwayIsFlagged) {
  const Trial trial = MakeTrial(3, Eigen::Vector3d(4, 0, 0));
  const CombinedRegistrationResult result = RegisterFiducialsAndSurface(
      trial.fiducials_measured, FiducialsInImage(), trial.surface_measured, Head().tree);
  std::cout << result.message << "\n";
  EXPECT_FALSE(result.fiducials_within_bound);
  EXPECT_FALSE(result.accepted);
  EXPECT_GT(result.max_fiducial_movement_mm, 1.0);
  EXPECT_NE(result.message.find("pulls the registration away"), std::string::npos)
      << result.message;
  ASSERT_EQ(result.fiducial_movement_mm.size(), 4u);
}

TEST(CombinedRegistrationTest, RefusesBadOptions) {
  const Trial trial = MakeTrial(1);
  CombinedRegistrationOptions options;
  options.fle_bound_mm = 0;
  EXPECT_THROW(RegisterFiducialsAndSurface(trial.fiducials_measured, FiducialsInImage(),
                                           trial.surface_measured, Head().tree, options),
               RefusedInput);
}

}  // namespace
}  // namespace ostnav::registration
