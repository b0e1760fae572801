// ICP of collected points onto the synthetic 200k-triangle head: convergence and accuracy from a
// 10 deg / 10 mm start with noise and outliers, failure reported (never a false success) from too
// far away, unconstrained surfaces reported, bad input refused.
#include "registration/icp.h"

#include "core/refused_input.h"
#include "tests/registration/head_case.h"
#include "tests/support/test_surfaces.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <limits>
#include <random>

namespace ostnav::registration {
namespace {

using testing::ErrorsOf;
using testing::Head;
using testing::PoseErrors;
using testing::TruePointsToSurface;

struct Case {
  std::vector<Eigen::Vector3d> measured;  // in the points frame, with noise and outliers
  std::vector<Eigen::Vector3d>
      true_samples;  // the noise-free positions of the inliers (points frame)
  std::vector<bool> outlier;
  Rigid3 initial = Rigid3::Identity();
};

// `count` face points (noise `sigma` per axis, `outliers` fraction) measured in the points frame,
// and an initial estimate `angle_deg` / `distance_mm` off the truth about the surface centroid.
Case MakeCase(int count, double sigma, double outliers, double angle_deg, double distance_mm,
              std::uint32_t seed) {
  const Rigid3 truth = TruePointsToSurface();
  const CollectedPoints noisy = SampleFacePoints(Head().mesh, count, sigma, outliers, seed);
  const CollectedPoints exact = SampleFacePoints(Head().mesh, count, 0.0, 0.0, seed);
  Case c;
  c.outlier = noisy.outlier;
  for (int i = 0; i < count; ++i) {
    c.measured.push_back(truth.inverse() * noisy.points[static_cast<size_t>(i)]);
    c.true_samples.push_back(truth.inverse() * exact.points[static_cast<size_t>(i)]);
  }
  std::mt19937 rng(seed + 1000);
  c.initial =
      RandomMotion(RadiansFromDegrees(angle_deg), distance_mm, Head().centroid, rng) * truth;
  return c;
}

PoseErrors Errors(const IcpResult& result, const Case& c) {
  return ErrorsOf(result.points_to_surface, TruePointsToSurface(), c.true_samples, Head().centroid);
}

void Print(const char* what, const IcpResult& result, const PoseErrors& errors) {
  std::cout << what << ": " << (result.converged ? "converged" : "NOT converged") << " ("
            << ToString(result.stop) << ") after " << result.iterations << " iterations ("
            << result.coarse_iterations << " trimmed), inliers " << result.inlier_count << ", rms "
            << result.rms_mm << " mm; error " << errors.rotation_deg << " deg, "
            << errors.centroid_mm << " mm at the surface centroid, " << errors.points_rms_mm
            << " mm RMS at the points\n";
}

TEST(IcpTest, ExactPointsLandOnTheTruth) {
  const Case c = MakeCase(500, 0.0, 0.0, 10, 10, 7);
  const IcpResult result = RegisterPointsToSurface(c.measured, Head().tree, c.initial);
  const PoseErrors errors = Errors(result, c);
  Print("exact", result, errors);
  ASSERT_TRUE(result.converged) << result.message;
  // Only what the convergence tolerances (1.5e-4 rad, 1e-2 mm per iteration) leave remains: with
  // exact data the steps shrink much faster than with noise.
  EXPECT_LT(errors.points_rms_mm, 1e-3);
  EXPECT_LT(result.rms_mm, 1e-3);
  EXPECT_EQ(result.inlier_count, 500);
}

// The brief's case: 10 deg / 10 mm start, 0.25 mm noise per axis, 10 % outliers 3-20 mm off the
// skin. Required: within 0.1 mm RMS of the truth at the collected points; the reference target
// is 0.05 deg / 0.07 mm at the surface centroid, asserted as well. Five seeds. On this face the
// noise floor itself (Cramer-Rao: sigma^2 (J^T J)^-1 for 900 inliers) is 0.057 deg RMS rotation
// and 0.034 mm RMS at the centroid, so these are noise-limited errors, not convergence errors
// (the exact-data test above lands at 1e-14).
TEST(IcpTest, PointToPlaneWithTukeyReachesTheNoiseFloor) {
  for (std::uint32_t seed = 1; seed <= 5; ++seed) {
    SCOPED_TRACE(seed);
    const Case c = MakeCase(1000, 0.25, 0.10, 10, 10, seed);
    const IcpResult result = RegisterPointsToSurface(c.measured, Head().tree, c.initial);
    const PoseErrors errors = Errors(result, c);
    Print("point-to-plane + Tukey", result, errors);
    ASSERT_TRUE(result.converged) << result.message;
    EXPECT_LT(errors.points_rms_mm, 0.1);
    EXPECT_LT(errors.rotation_deg, 0.05);
    EXPECT_LT(errors.centroid_mm, 0.07);
    // The RMS over inliers is the noise along the normal (0.25 mm), not more.
    EXPECT_LT(result.rms_mm, 0.3);
    EXPECT_GT(result.rms_mm, 0.15);
    // The outliers are recognised: none of them is an inlier (all are 3 mm or more off the skin
    // and Tukey's c is about 1.2 mm here), and at most 2 % of the good points are lost.
    int outliers_kept = 0, good_lost = 0, outliers = 0;
    for (size_t i = 0; i < c.outlier.size(); ++i) {
      outliers += c.outlier[i];
      outliers_kept += c.outlier[i] && result.inliers[i];
      good_lost += !c.outlier[i] && !result.inliers[i];
    }
    EXPECT_EQ(outliers, 100);
    EXPECT_EQ(outliers_kept, 0);
    EXPECT_LE(good_lost, 18);
    ASSERT_EQ(result.distances_mm.size(), 1000u);
  }
}

// From three times farther (30 deg / 30 mm) the coarse phase needs many more iterations; its
// Anderson acceleration must not cost robustness there: every seed still converges near the
// noise floor (measured: 0.02-0.06 deg, 0.01-0.05 mm at the centroid, 0.02-0.10 mm RMS at the
// points, after 8-31 iterations).
TEST(IcpTest, ConvergesFromThirtyDegreesAndThirtyMillimetres) {
  for (std::uint32_t seed = 1; seed <= 4; ++seed) {
    SCOPED_TRACE(seed);
    const Case c = MakeCase(1000, 0.25, 0.05, 30, 30, seed);
    const IcpResult result = RegisterPointsToSurface(c.measured, Head().tree, c.initial);
    const PoseErrors errors = Errors(result, c);
    Print("30 deg / 30 mm start", result, errors);
    ASSERT_TRUE(result.converged) << result.message;
    EXPECT_LT(errors.points_rms_mm, 0.15);
    EXPECT_LT(errors.rotation_deg, 0.1);
    EXPECT_LT(errors.centroid_mm, 0.1);
  }
}

// Point-to-point converges only linearly (the points slide slowly along the smooth skin): it
// needs hundreds of iterations, and is stopped at increments of 1e-4 rad and 1e-2 mm.
// Measured: 0.35-0.45 deg, 0.65-0.85 mm RMS at the points after 180-650 iterations. Looser
// requirement: 1 mm RMS at the points (point-to-plane: 0.1 mm), from about 20 mm at the start.
TEST(IcpTest, PointToPointConvergesToo) {
  IcpOptions options;
  options.metric = IcpMetric::kPointToPoint;
  options.max_iterations = 1000;
  options.rotation_tolerance_rad = 1e-4;
  options.translation_tolerance_mm = 1e-2;
  for (std::uint32_t seed = 1; seed <= 2; ++seed) {
    SCOPED_TRACE(seed);
    const Case c = MakeCase(1000, 0.25, 0.10, 10, 10, seed);
    const IcpResult result = RegisterPointsToSurface(c.measured, Head().tree, c.initial, options);
    const PoseErrors errors = Errors(result, c);
    Print("point-to-point + Tukey", result, errors);
    ASSERT_TRUE(result.converged) << result.message;
    EXPECT_LT(errors.points_rms_mm, 1.0);
  }
}

// Trimmed only (no robust phase): still within the 0.1 mm requirement.
TEST(IcpTest, TrimmedOnlyIsWithinTheRequirement) {
  IcpOptions options;
  options.kernel = RobustKernel::kNone;
  const Case c = MakeCase(1000, 0.25, 0.10, 10, 10, 11);
  const IcpResult result = RegisterPointsToSurface(c.measured, Head().tree, c.initial, options);
  const PoseErrors errors = Errors(result, c);
  Print("trimmed point-to-plane", result, errors);
  ASSERT_TRUE(result.converged) << result.message;
  EXPECT_LT(errors.points_rms_mm, 0.1);
}

// From 90 deg / 90 mm nothing converges on this surface (shared/ref/icp-measured.md). Whatever the
// result, it must not look like a success while being wrong: a converged result with an RMS
// at the noise level must be right; and some of the runs must actually report the failure.
TEST(IcpTest, StartTooFarAwayIsNeverAFalseSuccess) {
  int reported_failures = 0;
  for (std::uint32_t seed = 1; seed <= 8; ++seed) {
    SCOPED_TRACE(seed);
    const Case c = MakeCase(1000, 0.25, 0.05, 90, 90, seed);
    const IcpResult result = RegisterPointsToSurface(c.measured, Head().tree, c.initial);
    const PoseErrors errors = Errors(result, c);
    Print("90 deg / 90 mm start", result, errors);
    // Success-looking: converged with an RMS within twice the noise along the normal. Such a
    // result must be the right pose (the 10 deg runs reach 0.1 mm; from 90 deg the basin is
    // the same but the result must at least not be somewhere else).
    const bool looks_good = result.converged && result.rms_mm < 0.5;
    if (looks_good) {
      EXPECT_LT(errors.points_rms_mm, 0.5);
    } else {
      ++reported_failures;
    }
  }
  EXPECT_GE(reported_failures, 4);
}

TEST(IcpTest, FlatSurfaceIsReportedAsUnconstrained) {
  const TriangleMesh square = MakeFlatSquare(200, 40);
  const ClosestPointTree tree(square);
  std::mt19937 rng(3);
  std::vector<Eigen::Vector3d> points = SampleSurface(square, 300, rng);
  const Rigid3 initial =
      FromRotationVector(Eigen::Vector3d(0.02, 0.01, 0.0), Eigen::Vector3d(1, 2, 3));
  const IcpResult result = RegisterPointsToSurface(points, tree, initial);
  std::cout << result.message << "\n";
  EXPECT_FALSE(result.converged);
  EXPECT_EQ(result.stop, IcpStop::kUnconstrained);
  EXPECT_NE(result.message.find("does not determine"), std::string::npos) << result.message;
}

TEST(IcpTest, CylinderIsReportedAsUnconstrained) {
  const TriangleMesh cylinder = MakeCylinder(40, 200, 256, 100);
  const ClosestPointTree tree(cylinder);
  std::mt19937 rng(4);
  std::vector<Eigen::Vector3d> points = SampleSurface(cylinder, 300, rng);
  const Rigid3 initial =
      FromRotationVector(Eigen::Vector3d(0.0, 0.02, 0.0), Eigen::Vector3d(1, 0, 2));
  const IcpResult result = RegisterPointsToSurface(points, tree, initial);
  std::cout << result.message << "\n";
  EXPECT_FALSE(result.converged);
  EXPECT_EQ(result.stop, IcpStop::kUnconstrained);
  // The free directions are the rotation about the axis and the translation along it (z).
  EXPECT_TRUE(result.message.find("(0, 0, 1)") != std::string::npos ||
              result.message.find("(0, 0, -1)") != std::string::npos ||
              result.message.find("(-0, -0, 1)") != std::string::npos ||
              result.message.find("(-0, -0, -1)") != std::string::npos)
      << result.message;
}

// The approximate closest points of the first coarse iterations (IcpOptions::
// coarse_relative_error) change where the coarse phase goes, not where the registration lands:
// from 10 deg / 10 mm and from 30 deg / 30 mm the exact and the approximate runs end within the
// stopping tolerances of each other (0.009 deg, 0.01 mm per step; the noise floor is 0.057 deg,
// 0.034 mm), at the same inliers. Measured: at most 0.002 deg and 0.004 mm RMS at the points apart.
TEST(IcpTest, ApproximateCoarseSearchLandsWhereTheExactOneDoes) {
  for (const double start : {10.0, 30.0}) {
    for (std::uint32_t seed = 1; seed <= 3; ++seed) {
      SCOPED_TRACE(::testing::Message() << start << " deg/mm, seed " << seed);
      const Case c = MakeCase(1000, 0.25, 0.05, start, start, seed);
      IcpOptions exact;
      exact.coarse_relative_error = 0;
      const IcpResult reference =
          RegisterPointsToSurface(c.measured, Head().tree, c.initial, exact);
      const IcpResult result = RegisterPointsToSurface(c.measured, Head().tree, c.initial);
      ASSERT_TRUE(reference.converged) << reference.message;
      ASSERT_TRUE(result.converged) << result.message;
      Print("exact coarse", reference, Errors(reference, c));
      Print("approximate coarse", result, Errors(result, c));
      const PoseErrors apart = ErrorsOf(result.points_to_surface, reference.points_to_surface,
                                        c.true_samples, Head().centroid);
      std::cout << "apart: " << apart.rotation_deg << " deg, " << apart.points_rms_mm
                << " mm RMS at the points\n";
      EXPECT_LT(apart.rotation_deg, 0.009);
      EXPECT_LT(apart.points_rms_mm, 0.01);
      EXPECT_EQ(result.inliers, reference.inliers);
    }
  }
}

TEST(IcpTest, RefusesBadInput) {
  const ClosestPointTree& tree = Head().tree;
  const std::vector<Eigen::Vector3d> five(5, Eigen::Vector3d(0, 90, 0));
  EXPECT_THROW(RegisterPointsToSurface({}, tree, Rigid3::Identity()), RefusedInput);
  EXPECT_THROW(RegisterPointsToSurface(five, tree, Rigid3::Identity()), RefusedInput);

  std::vector<Eigen::Vector3d> points = SampleFacePoints(Head().mesh, 20, 0, 0, 1).points;
  points[7].y() = std::numeric_limits<double>::quiet_NaN();
  try {
    RegisterPointsToSurface(points, tree, Rigid3::Identity());
    ADD_FAILURE() << "a NaN point was accepted";
  } catch (const RefusedInput& e) {
    EXPECT_NE(std::string(e.what()).find("point 7"), std::string::npos) << e.what();
  }

  points[7].y() = 90;
  IcpAnchors anchors;
  anchors.in_points_frame = {Eigen::Vector3d::Zero()};
  anchors.weight = 1;
  EXPECT_THROW(RegisterPointsToSurface(points, tree, Rigid3::Identity(), {}, anchors),
               RefusedInput);
  IcpOptions bad;
  bad.trim_fraction = 1.0;
  EXPECT_THROW(RegisterPointsToSurface(points, tree, Rigid3::Identity(), bad), RefusedInput);
  for (const double relative_error :
       {-0.5, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    IcpOptions approximate;
    approximate.coarse_relative_error = relative_error;
    EXPECT_THROW(RegisterPointsToSurface(points, tree, Rigid3::Identity(), approximate),
                 RefusedInput)
        << relative_error;
  }

  EXPECT_THROW(ClosestPointTree(TriangleMesh{}), RefusedInput);
}

}  // namespace
}  // namespace ostnav::registration
