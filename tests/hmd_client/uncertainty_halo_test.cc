// The uncertainty halo against Monte Carlo: sample the chain's poses and the registration from
// their covariances, and count how many true points fall inside the 95 % radius.

#include "hmd_client/uncertainty_halo.h"

#include "core/pose_covariance.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <iostream>
#include <random>

namespace ostnav {
namespace {

// A sample of N(0, covariance) (covariance positive semi-definite).
template <int N>
Eigen::Matrix<double, N, 1> Sample(const Eigen::Matrix<double, N, N>& covariance,
                                   std::mt19937& rng) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, N, N>> eigen(covariance);
  std::normal_distribution<double> normal;
  Eigen::Matrix<double, N, 1> z;
  for (int i = 0; i < N; ++i) z(i) = normal(rng);
  return eigen.eigenvectors() * (eigen.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal() * z);
}

PoseCovariance AnisotropicPoseCovariance(double angle_sigma_rad, double position_sigma_mm,
                                         unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::Matrix<double, 6, 6> a;
  for (int i = 0; i < 36; ++i) a(i / 6, i % 6) = u(rng);
  Eigen::Matrix<double, 6, 1> scale;
  scale << Eigen::Vector3d::Constant(angle_sigma_rad), Eigen::Vector3d::Constant(position_sigma_mm);
  const Eigen::Matrix<double, 6, 6> s = scale.asDiagonal() * a;
  return s * s.transpose() / 6.0;
}

// An eye 1280x720 at the HMD frame (looking along the HMD's z).
SpaamMatrix Eye() {
  EyeCamera eye;
  eye.intrinsics = {1750, 1750, 0, 640, 360, 1280, 720};
  eye.hmd_to_eye = FromRotationVector({0.05, -0.02, 0.01}, {-32, 5, 10});
  return ComposeSpaam(eye);
}

TEST(UncertaintyHalo, IsotropicRadiiAreTheChiSquareQuantiles) {
  const double sigma = 0.7;
  EXPECT_NEAR(RadiusContaining(Eigen::Matrix3d(Eigen::Matrix3d::Identity() * sigma * sigma)),
              std::sqrt(kChiSquare95ThreeDof) * sigma, 1e-4 * sigma);
  EXPECT_NEAR(RadiusContaining(Eigen::Matrix2d(Eigen::Matrix2d::Identity() * sigma * sigma)),
              std::sqrt(kChiSquare95TwoDof) * sigma, 1e-6 * sigma);
  // One dimension only: the 95 % two-sided normal quantile, 1.95996 sigma.
  Eigen::Matrix2d line = Eigen::Matrix2d::Zero();
  line(0, 0) = sigma * sigma;
  EXPECT_NEAR(RadiusContaining(line), 1.959964 * sigma, 1e-4 * sigma);
  EXPECT_EQ(RadiusContaining(Eigen::Matrix3d(Eigen::Matrix3d::Zero())), 0.0);
}

TEST(UncertaintyHalo, ProjectionJacobianMatchesFiniteDifferences) {
  const SpaamMatrix g = Eye();
  const Eigen::Vector3d p(40, -25, 480);
  const Eigen::Matrix<double, 2, 3> j = ProjectionJacobian(g, p);
  for (int k = 0; k < 3; ++k) {
    Eigen::Vector3d step = Eigen::Vector3d::Zero();
    step(k) = 1e-3;
    const Eigen::Vector2d numeric = ((g * (p + step).homogeneous()).hnormalized() -
                                     (g * (p - step).homogeneous()).hnormalized()) /
                                    2e-3;
    EXPECT_LT((numeric - j.col(k)).norm(), 1e-6);
  }
}

// The planned target: known in image coordinates with the registration's TRE, placed by the
// registration (image -> reference), the patient reference (-> tracker) and the HMD
// (tracker -> HMD); the instrument tip through the stylus's pose. Radii vs 20,000 samples.
TEST(UncertaintyHalo, NinetyFivePercentOfMonteCarloSamplesInside) {
  const Rigid3 image_to_reference = FromRotationVector({0.3, 0.1, -0.2}, {10, 20, -30});
  const Rigid3 reference_to_tracker = FromRotationVector({-0.5, 0.9, 0.1}, {50, -80, -1400});
  const Rigid3 hmd_to_tracker = FromRotationVector({0.2, 3.0, 0.1}, {30, -100, -950});
  const PoseCovariance reference_covariance = AnisotropicPoseCovariance(0.002, 0.15, 1);
  const PoseCovariance hmd_covariance = AnisotropicPoseCovariance(0.0015, 0.2, 2);
  const double tre_rms_mm = 0.6;
  // A target that lands about 450 mm in front of the HMD.
  const Eigen::Vector3d target_in_hmd(20, -10, 450);
  const Eigen::Vector3d target_in_image =
      image_to_reference.inverse() *
      (reference_to_tracker.inverse() * (hmd_to_tracker * target_in_hmd));

  UncertainPoint start{target_in_image, TreCovariance(tre_rms_mm), true};
  const UncertainLink registration{image_to_reference, PoseCovariance::Zero()};
  const UncertainLink reference{reference_to_tracker, reference_covariance};
  const UncertainLink tracker_to_hmd = InverseLink({hmd_to_tracker, hmd_covariance});
  const UncertainPoint in_hmd = PropagatePoint(start, {registration, reference, tracker_to_hmd});
  ASSERT_LT((in_hmd.point - target_in_hmd).norm(), 1e-9);
  const SpaamMatrix eye = Eye();
  const Halo halo = ComputeHalo(eye, in_hmd);
  ASSERT_TRUE(halo.on_screen);
  EXPECT_TRUE(halo.complete);

  std::mt19937 rng(42);
  const int samples = 20000;
  int inside_mm = 0;
  int inside_px = 0;
  for (int i = 0; i < samples; ++i) {
    const Eigen::Vector3d image_point = target_in_image + Sample<3>(TreCovariance(tre_rms_mm), rng);
    const Rigid3 reference_true =
        Se3Exp(Sample<6>(reference_covariance, rng)) * reference_to_tracker;
    const Rigid3 hmd_true = Se3Exp(Sample<6>(hmd_covariance, rng)) * hmd_to_tracker;
    const Eigen::Vector3d truth =
        hmd_true.inverse() * (reference_true * (image_to_reference * image_point));
    if ((truth - in_hmd.point).norm() <= halo.radius_95_mm) ++inside_mm;
    const Eigen::Vector2d pixel = (eye * truth.homogeneous()).hnormalized();
    if ((pixel - halo.centre_px).norm() <= halo.radius_95_px) ++inside_px;
  }
  const double fraction_mm = double(inside_mm) / samples;
  const double fraction_px = double(inside_px) / samples;
  std::cout << "halo: radius " << halo.radius_95_mm << " mm (3-D), " << halo.radius_95_px
            << " px (2-D); Monte Carlo inside: " << fraction_mm << " (mm), " << fraction_px
            << " (px) of " << samples << "\n";
  // Standard error of a 95 % fraction over 20,000 samples: 0.0015.
  EXPECT_NEAR(fraction_mm, 0.95, 0.01);
  EXPECT_NEAR(fraction_px, 0.95, 0.01);
}

TEST(UncertaintyHalo, UnknownCovarianceMakesTheHaloIncomplete) {
  const UncertainPoint start{Eigen::Vector3d(0, 0, 400), TreCovariance(0.5), true};
  const UncertainPoint p = PropagatePoint(start, {UncertainLink{Rigid3::Identity(), std::nullopt}});
  EXPECT_FALSE(p.complete);
  EXPECT_FALSE(ComputeHalo(Eye(), p).complete);
  TimedPose pose;
  pose.covariance = PoseCovariance::Identity() * 1e-4;
  EXPECT_TRUE(LinkFrom(pose).covariance.has_value());
  // Behind the eye: a radius in mm, nothing on screen.
  const UncertainPoint behind{Eigen::Vector3d(0, 0, -400), TreCovariance(0.5), true};
  EXPECT_FALSE(ComputeHalo(Eye(), behind).on_screen);
  EXPECT_GT(ComputeHalo(Eye(), behind).radius_95_mm, 0.0);
}

}  // namespace
}  // namespace ostnav
