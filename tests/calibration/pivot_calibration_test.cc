// Pivot calibration against synthetic ground truth (seeded noise and outliers), its refusals,
// and a real PLUS recording that is a sweep, not a pivot.
#include "calibration/pivot_calibration.h"

#include "core/refused_input.h"
#include "core/rigid_transform.h"
#include "core/sequence_file.h"

#include <gtest/gtest.h>
#include <Eigen/SVD>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace ostnav::calibration {
namespace {

// Ground truth: a 160 mm stylus whose markers are not on the shaft, pivoting about a divot 1.2 m
// in front of a Vicra.
const Eigen::Vector3d kTipInTool(12.5, -4.0, -158.0);
const Eigen::Vector3d kPivotInTracker(40.0, -25.0, -1200.0);

struct PivotSimulation {
  int pose_count = 1000;
  double max_tilt_deg = 35;  // tilt of the stylus around the divot, from its mean direction
  double max_spin_deg = 60;  // turn about the tool z axis
  // Noise on every pose, modelled on the tool pose rather than on single markers:
  // translation noise, per axis, and a small rotation noise (rotation vector, per axis, applied
  // in the tool frame), which moves the tip by about 158 mm * angle.
  double translation_noise_mm = 0.25;
  double rotation_noise_rad = 0.0015;  // 0.086 deg
  // Gross outliers: the tip slipped out of the divot (3-30 mm) or a mis-tracked frame.
  double outlier_fraction = 0;
  std::uint32_t seed = 42;
};

struct SimulatedPoses {
  std::vector<TimedPose> poses;
  std::vector<bool> is_outlier;
  std::vector<double> true_residual_mm;  // |R_i tip + t_i - pivot| with the true tip and pivot
};

Eigen::Vector3d RandomUnit(std::mt19937& random) {
  std::normal_distribution<double> normal(0, 1);
  return Eigen::Vector3d(normal(random), normal(random), normal(random)).normalized();
}

SimulatedPoses Simulate(const PivotSimulation& s) {
  std::mt19937 random(s.seed);
  std::uniform_real_distribution<double> unit(0, 1);
  std::normal_distribution<double> translation_noise(0, s.translation_noise_mm);
  std::normal_distribution<double> rotation_noise(0, s.rotation_noise_rad);
  // The stylus's mean orientation: roughly pointing away from the tracker, markers towards it.
  const Eigen::Matrix3d mean_orientation =
      FromRotationVector(Eigen::Vector3d(0.3, -2.2, 0.4)).linear();
  SimulatedPoses out;
  for (int i = 0; i < s.pose_count; ++i) {
    const double tilt = RadiansFromDegrees(s.max_tilt_deg) * std::sqrt(unit(random));
    const double tilt_direction = 2 * 3.14159265358979 * unit(random);
    const double spin = RadiansFromDegrees(s.max_spin_deg) * (2 * unit(random) - 1);
    const Eigen::Matrix3d rotation =
        FromRotationVector(tilt *
                           Eigen::Vector3d(std::cos(tilt_direction), std::sin(tilt_direction), 0))
            .linear() *
        mean_orientation * FromRotationVector(spin * Eigen::Vector3d::UnitZ()).linear();
    TimedPose pose;
    pose.status = PoseStatus::kOk;
    pose.timestamp_s = i / 60.0;
    pose.transform.linear() = rotation * FromRotationVector(Eigen::Vector3d(rotation_noise(random),
                                                                            rotation_noise(random),
                                                                            rotation_noise(random)))
                                             .linear();
    pose.transform.translation() =
        kPivotInTracker - rotation * kTipInTool +
        Eigen::Vector3d(translation_noise(random), translation_noise(random),
                        translation_noise(random));
    const bool outlier = unit(random) < s.outlier_fraction;
    if (outlier) {
      if (unit(random) < 0.5) {
        pose.transform.translation() += (3 + 27 * unit(random)) * RandomUnit(random);
      } else {
        pose.transform.linear() =
            FromRotationVector(RadiansFromDegrees(5 + 15 * unit(random)) * RandomUnit(random))
                .linear() *
            pose.transform.linear();
      }
    }
    out.poses.push_back(pose);
    out.is_outlier.push_back(outlier);
    out.true_residual_mm.push_back((pose.transform * kTipInTool - kPivotInTracker).norm());
  }
  return out;
}

double TipError(const PivotResult& r) {
  return (r.tip_in_tool_mm - kTipInTool).norm();
}
double PivotError(const PivotResult& r) {
  return (r.pivot_in_reference_mm - kPivotInTracker).norm();
}

PivotOptions Options(PivotMethod method, bool refine) {
  PivotOptions options;
  options.method = method;
  options.refine = refine;
  return options;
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

TEST(PivotCalibration, NoiseFreeAlgebraicIsExact) {
  PivotSimulation s;
  s.pose_count = 50;
  s.translation_noise_mm = 0;
  s.rotation_noise_rad = 0;
  const PivotResult r = CalibratePivot(Simulate(s).poses, Options(PivotMethod::kAlgebraic, false));
  EXPECT_LT(TipError(r), 1e-9);
  EXPECT_LT(PivotError(r), 1e-9);
  EXPECT_LT(r.rms_mm, 1e-9);
  EXPECT_EQ(r.inlier_count, 50);
  EXPECT_EQ(r.residual_mm.size(), 50u);
  EXPECT_TRUE(r.confident()) << r.quality_reason;
  EXPECT_FALSE(r.refined);
  // 35 degrees of tilt: the spread is large and the system well conditioned.
  EXPECT_GT(r.rotation_spread_deg, 30);
  EXPECT_GT(r.normalized_smallest_singular_value, 0.1);
}

// The conditioning is computed from a 3x3 SVD of sum R_i (the normal matrix of [R_i | -I] has
// eigenvalues n +- sigma_k(sum R_i)); check it against the SVD of the stacked 3n x 6 system.
TEST(PivotCalibration, ReportedConditioningIsThatOfTheStackedSystem) {
  PivotSimulation s;
  s.pose_count = 80;
  const std::vector<TimedPose> poses = Simulate(s).poses;
  const PivotResult r = CalibratePivot(poses, Options(PivotMethod::kAlgebraic, false));
  Eigen::MatrixXd a(3 * poses.size(), 6);
  for (std::size_t k = 0; k < poses.size(); ++k) {
    a.block<3, 3>(3 * k, 0) = poses[k].transform.linear();
    a.block<3, 3>(3 * k, 3) = -Eigen::Matrix3d::Identity();
  }
  const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(a).singularValues();
  EXPECT_NEAR(r.smallest_singular_value, sv(5), 1e-9 * sv(0));
  EXPECT_NEAR(r.condition_number, sv(0) / sv(5), 1e-9 * sv(0) / sv(5));
  EXPECT_NEAR(r.normalized_smallest_singular_value, sv(5) / std::sqrt(80.0), 1e-9);
}

TEST(PivotCalibration, EveryMethodIsExactWithoutNoise) {
  PivotSimulation s;
  s.pose_count = 60;
  s.translation_noise_mm = 0;
  s.rotation_noise_rad = 0;
  const std::vector<TimedPose> poses = Simulate(s).poses;
  for (PivotMethod method : {PivotMethod::kAlgebraic, PivotMethod::kSphereFit, PivotMethod::kRansac,
                             PivotMethod::kSigmaRejection}) {
    for (bool refine : {false, true}) {
      SCOPED_TRACE(std::string(ToString(method)) + (refine ? " + Ceres" : ""));
      const PivotResult r = CalibratePivot(poses, Options(method, refine));
      EXPECT_LT(TipError(r), 1e-6);
      EXPECT_LT(PivotError(r), 1e-6);
      EXPECT_EQ(r.inlier_count, 60);
      EXPECT_EQ(r.method, method);
      EXPECT_EQ(r.refined, refine);
    }
  }
}

// 1000 poses (about 17 s at 60 Hz), 0.25 mm translation noise per axis plus 0.086 deg rotation
// noise (per-pose residual RMS about 0.55 mm), and 5 % gross outliers.
TEST(PivotCalibration, RansacAndCeresRecoverTheTipDespiteNoiseAndOutliers) {
  PivotSimulation s;
  s.outlier_fraction = 0.05;
  const SimulatedPoses simulated = Simulate(s);
  const PivotResult closed_form =
      CalibratePivot(simulated.poses, Options(PivotMethod::kAlgebraic, false));
  const PivotResult robust = CalibratePivot(simulated.poses, Options(PivotMethod::kRansac, true));

  // Measured values, in the XML report (--gtest_output=xml).
  RecordProperty("robust_tip_error_mm", std::to_string(TipError(robust)));
  RecordProperty("robust_pivot_error_mm", std::to_string(PivotError(robust)));
  RecordProperty("closed_form_tip_error_mm", std::to_string(TipError(closed_form)));
  RecordProperty("robust_rms_mm", std::to_string(robust.rms_mm));
  EXPECT_LT(TipError(robust), 0.1);
  EXPECT_LT(PivotError(robust), 0.1);
  EXPECT_LT(TipError(robust), TipError(closed_form));
  EXPECT_GT(TipError(closed_form), 0.1);  // the outliers do hurt the closed form
  EXPECT_TRUE(robust.confident()) << robust.quality_reason;
  EXPECT_LT(robust.rms_mm, 0.8);
  EXPECT_FALSE(closed_form.confident());  // its RMS includes the outliers

  // Every injected outlier that moved the tip by more than 2 mm is rejected (a rotation glitch
  // about an axis near the shaft barely moves the tip, so it is no outlier); few noisy poses are.
  int outliers = 0, gross = 0, rejected_gross = 0, rejected_inliers = 0;
  ASSERT_EQ(robust.inlier.size(), simulated.poses.size());
  for (std::size_t k = 0; k < simulated.poses.size(); ++k) {
    if (simulated.is_outlier[k]) {
      ++outliers;
      if (simulated.true_residual_mm[k] > 2.0) {
        ++gross;
        if (!robust.inlier[k]) ++rejected_gross;
      }
    } else if (!robust.inlier[k]) {
      ++rejected_inliers;
    }
  }
  EXPECT_GT(outliers, 30);
  EXPECT_GT(gross, 0.9 * outliers);
  EXPECT_EQ(rejected_gross, gross);
  EXPECT_LT(rejected_inliers, 0.03 * s.pose_count);
}

// Yaniv 2015 found RANSAC variants robust to 30 % outliers: 1000 poses, 30 % gross outliers.
TEST(PivotCalibration, RansacAndCeresHoldWithThirtyPercentOutliers) {
  PivotSimulation s;
  s.outlier_fraction = 0.3;
  s.seed = 30;
  const std::vector<TimedPose> poses = Simulate(s).poses;
  const PivotResult closed_form = CalibratePivot(poses, Options(PivotMethod::kAlgebraic, false));
  const PivotResult robust = CalibratePivot(poses, Options(PivotMethod::kRansac, true));
  RecordProperty("robust_tip_error_mm", std::to_string(TipError(robust)));
  RecordProperty("closed_form_tip_error_mm", std::to_string(TipError(closed_form)));
  EXPECT_LT(TipError(robust), 0.1);
  EXPECT_LT(PivotError(robust), 0.1);
  EXPECT_GT(TipError(closed_form), 1.0);
  EXPECT_TRUE(robust.confident()) << robust.quality_reason;
  EXPECT_NEAR(robust.inlier_count, 700, 40);
}

// The Ceres refinement alone (started from the contaminated closed form) also removes the
// outliers' pull: the robust loss, not the RANSAC, does the work here.
TEST(PivotCalibration, CeresRefinementBeatsTheClosedFormOnOutliers) {
  PivotSimulation s;
  s.outlier_fraction = 0.05;
  s.seed = 7;
  const std::vector<TimedPose> poses = Simulate(s).poses;
  const PivotResult closed_form = CalibratePivot(poses, Options(PivotMethod::kAlgebraic, false));
  for (RobustLoss loss : {RobustLoss::kCauchy, RobustLoss::kHuber}) {
    PivotOptions options = Options(PivotMethod::kAlgebraic, true);
    options.refinement.loss = loss;
    const PivotResult refined = CalibratePivot(poses, options);
    RecordProperty(std::string(loss == RobustLoss::kCauchy ? "cauchy" : "huber") + "_tip_error_mm",
                   std::to_string(TipError(refined)));
    EXPECT_LT(TipError(refined), TipError(closed_form));
    EXPECT_LT(TipError(refined), 0.1);
    EXPECT_LT(PivotError(refined), 0.1);
  }
}

TEST(PivotCalibration, SigmaRejectionPerPoseRecoversTheTip) {
  PivotSimulation s;
  s.outlier_fraction = 0.05;
  s.seed = 11;
  const SimulatedPoses simulated = Simulate(s);
  const PivotResult r =
      CalibratePivot(simulated.poses, Options(PivotMethod::kSigmaRejection, false));
  RecordProperty("tip_error_mm", std::to_string(TipError(r)));
  RecordProperty("inliers", r.inlier_count);
  EXPECT_LT(TipError(r), 0.1);
  EXPECT_LT(PivotError(r), 0.1);
  for (std::size_t k = 0; k < simulated.poses.size(); ++k) {
    if (simulated.is_outlier[k] && r.residual_mm[k] > 2.0) {
      EXPECT_FALSE(r.inlier[k]) << k;
    }
  }
}

// Sphere fit (scikit-surgery's alternative) against the algebraic method on the same noisy poses
// without outliers: both recover the tip; the residuals mean the same thing for both.
TEST(PivotCalibration, SphereFitIsComparableWithoutOutliers) {
  PivotSimulation s;
  s.seed = 3;
  const std::vector<TimedPose> poses = Simulate(s).poses;
  const PivotResult algebraic = CalibratePivot(poses, Options(PivotMethod::kAlgebraic, false));
  const PivotResult sphere = CalibratePivot(poses, Options(PivotMethod::kSphereFit, false));
  RecordProperty("algebraic_tip_error_mm", std::to_string(TipError(algebraic)));
  RecordProperty("sphere_tip_error_mm", std::to_string(TipError(sphere)));
  EXPECT_LT(TipError(algebraic), 0.1);
  EXPECT_LT(TipError(sphere), 0.3);
  EXPECT_LT(PivotError(sphere), 0.3);
  // The algebraic solution minimises the summed squared residuals: the sphere fit cannot beat it.
  EXPECT_LE(algebraic.rms_mm, sphere.rms_mm + 1e-12);
  EXPECT_LT(sphere.rms_mm, 0.8);
}

TEST(PivotCalibration, HighNoiseIsFlaggedPoor) {
  PivotSimulation s;
  s.pose_count = 200;
  s.translation_noise_mm = 2.0;
  PivotOptions options = Options(PivotMethod::kAlgebraic, false);
  const PivotResult r = CalibratePivot(Simulate(s).poses, options);
  EXPECT_GT(r.rms_mm, 1.0);
  EXPECT_EQ(r.quality, PivotQuality::kPoor);
  EXPECT_FALSE(r.confident());
  EXPECT_NE(r.quality_reason.find("RMS"), std::string::npos) << r.quality_reason;
  // The limit is an option: with PLUS's 5 mm the same result is accepted.
  options.poor_rms_mm = 5.0;
  EXPECT_TRUE(CalibratePivot(Simulate(s).poses, options).confident());
}

// With the default RANSAC + Ceres the inlier RMS is bounded by the 1 mm threshold, so noisy
// tracking must show in the inlier count: the result is poor or refused, never confident.
TEST(PivotCalibration, NoisyTrackingIsNeverConfidentWithTheRobustDefault) {
  for (double noise_mm : {0.8, 2.0}) {
    SCOPED_TRACE(noise_mm);
    PivotSimulation s;
    s.pose_count = 200;
    s.translation_noise_mm = noise_mm;
    try {
      const PivotResult r = CalibratePivot(Simulate(s).poses);
      EXPECT_FALSE(r.confident()) << "rms " << r.rms_mm << " inliers " << r.inlier_count;
      EXPECT_NE(r.quality_reason.find("inliers"), std::string::npos) << r.quality_reason;
    } catch (const RefusedInput& refused) {
      EXPECT_NE(std::string(refused.what()).find("noisier than the threshold"), std::string::npos)
          << refused.what();
    }
  }
}

TEST(PivotCalibration, SkippedPosesAreCountedAndIndexed) {
  PivotSimulation s;
  s.pose_count = 100;
  std::vector<TimedPose> poses = Simulate(s).poses;
  for (std::size_t k : {3u, 17u, 18u, 50u, 99u}) {
    poses[k].status = k % 2 ? PoseStatus::kMissing : PoseStatus::kOutOfVolume;
    // Non-OK values may hold garbage (PLUS writes whatever it had); it must not matter.
    poses[k].transform.translation().x() = std::numeric_limits<double>::quiet_NaN();
  }
  const PivotResult r = CalibratePivot(poses);
  EXPECT_EQ(r.skipped_count, 5);
  EXPECT_EQ(r.usable_count, 95);
  ASSERT_EQ(r.pose_index.size(), 95u);
  EXPECT_EQ(r.pose_index[3], 4u);  // input 3 was skipped
  EXPECT_EQ(r.pose_index.back(), 98u);
  EXPECT_LT(TipError(r), 0.3);
}

TEST(PivotCalibration, RefusesTooLittleRotation) {
  PivotSimulation s;
  s.pose_count = 200;
  s.max_tilt_deg = 6;  // with the spin limited too, the spread stays under 10 degrees
  s.max_spin_deg = 3;
  const std::vector<TimedPose> poses = Simulate(s).poses;
  std::vector<Eigen::Matrix3d> rotations;
  for (const TimedPose& pose : poses) rotations.push_back(pose.transform.linear());
  EXPECT_LT(RotationSpreadDeg(rotations), 10.0);
  EXPECT_GT(RotationSpreadDeg(rotations), 5.0);
  const std::string message = RefusalMessage([&] { CalibratePivot(poses); });
  EXPECT_NE(message.find("less than the 15 deg"), std::string::npos) << message;
}

// SlicerIGT#61: a stylus lying still gave no feedback. Here it is refused, with the reason.
TEST(PivotCalibration, RefusesAStillStylus) {
  PivotSimulation s;
  s.pose_count = 300;
  s.max_tilt_deg = 0;
  s.max_spin_deg = 0;
  const std::string message = RefusalMessage([&] { CalibratePivot(Simulate(s).poses); });
  EXPECT_NE(message.find("turned by at most 0."), std::string::npos) << message;
}

TEST(PivotCalibration, RotationSpreadIsTheLargestAngleFromTheMeanRotation) {
  std::vector<Eigen::Matrix3d> rotations;
  for (double deg : {-10.0, -4.0, 0.0, 4.0, 10.0}) {
    rotations.push_back(
        FromRotationVector(RadiansFromDegrees(deg) * Eigen::Vector3d::UnitY()).linear());
  }
  EXPECT_NEAR(RotationSpreadDeg(rotations), 10.0, 1e-9);
}

TEST(PivotCalibration, RefusesTooFewPoses) {
  PivotSimulation s;
  s.pose_count = 5;
  const std::string message = RefusalMessage([&] { CalibratePivot(Simulate(s).poses); });
  EXPECT_NE(message.find("5 usable (OK) poses of 5"), std::string::npos) << message;
  EXPECT_NE(message.find("10 needed"), std::string::npos) << message;
}

TEST(PivotCalibration, RefusesWhenNoPoseIsOk) {
  PivotSimulation s;
  s.pose_count = 100;
  std::vector<TimedPose> poses = Simulate(s).poses;
  for (TimedPose& pose : poses) pose.status = PoseStatus::kMissing;
  const std::string message = RefusalMessage([&] { CalibratePivot(poses); });
  EXPECT_NE(message.find("0 usable (OK) poses of 100 (100 not OK)"), std::string::npos) << message;
}

TEST(PivotCalibration, RefusesNanInAnOkPoseAndNamesIt) {
  PivotSimulation s;
  s.pose_count = 100;
  std::vector<TimedPose> poses = Simulate(s).poses;
  poses[42].transform.linear()(1, 2) = std::numeric_limits<double>::quiet_NaN();
  const std::string message = RefusalMessage([&] { CalibratePivot(poses); });
  EXPECT_NE(message.find("pose 42 is marked OK but has a number that is not finite"),
            std::string::npos)
      << message;
}

TEST(PivotCalibration, RefusesANonRigidOkPose) {
  PivotSimulation s;
  s.pose_count = 100;
  std::vector<TimedPose> poses = Simulate(s).poses;
  poses[7].transform.linear() *= 1.01;  // a 1 % scale is not a rotation
  const std::string message = RefusalMessage([&] { CalibratePivot(poses); });
  EXPECT_NE(message.find("pose 7 is marked OK but its rotation is not orthonormal"),
            std::string::npos)
      << message;
}

// Spinning about one axis only: plenty of rotation, but the tip is unobservable along that axis
// (the stacked system has rank 5).
TEST(PivotCalibration, RefusesRotationAboutASingleAxis) {
  std::mt19937 random(5);
  std::uniform_real_distribution<double> angle(-1.2, 1.2);
  std::normal_distribution<double> noise(0, 0.1);
  const Eigen::Vector3d axis_in_tracker = Eigen::Vector3d(0.2, 0.3, 1).normalized();
  std::vector<TimedPose> poses;
  for (int i = 0; i < 100; ++i) {
    TimedPose pose;
    pose.status = PoseStatus::kOk;
    pose.transform.linear() = FromRotationVector(angle(random) * axis_in_tracker).linear();
    pose.transform.translation() = kPivotInTracker - pose.transform.linear() * kTipInTool +
                                   Eigen::Vector3d(noise(random), noise(random), noise(random));
    poses.push_back(pose);
  }
  const std::string message = RefusalMessage([&] { CalibratePivot(poses); });
  EXPECT_NE(message.find("rotate about a single axis"), std::string::npos) << message;
}

TEST(PivotCalibration, RefusesBadOptions) {
  PivotSimulation s;
  const std::vector<TimedPose> poses = Simulate(s).poses;
  PivotOptions options;
  options.inlier_threshold_mm = 0;
  EXPECT_THROW(CalibratePivot(poses, options), std::invalid_argument);
  options = {};
  options.min_usable_poses = 2;
  EXPECT_THROW(CalibratePivot(poses, options), std::invalid_argument);
  options = {};
  options.refinement.loss_scale_mm = -1;
  EXPECT_THROW(CalibratePivot(poses, options), std::invalid_argument);
}

// The same seed gives the same result.
TEST(PivotCalibration, RansacIsReproducible) {
  PivotSimulation s;
  s.pose_count = 300;
  s.outlier_fraction = 0.1;
  const std::vector<TimedPose> poses = Simulate(s).poses;
  const PivotResult a = CalibratePivot(poses, Options(PivotMethod::kRansac, false));
  const PivotResult b = CalibratePivot(poses, Options(PivotMethod::kRansac, false));
  EXPECT_EQ(a.tip_in_tool_mm, b.tip_in_tool_mm);
  EXPECT_EQ(a.inlier, b.inlier);
}

// PLUS's ReferenceToRASCalibration.igs.mha: 93 frames of StylusToTracker and ReferenceToTracker
// recorded while the stylus swept over points (a landmark sweep, not a pivot). Composed into
// StylusToReference, it must be refused or flagged poor; a confident tip would be a lie.
TEST(PivotCalibration, RealPlusSweepIsNotAConfidentPivot) {
  const Sequence sequence = ReadSequenceFile(
      std::string(OSTNAV_SHARED_DIR) + "/data/plus/TestImages/ReferenceToRASCalibration.igs.mha");
  ASSERT_EQ(sequence.frames.size(), 93u);
  std::vector<TimedPose> stylus_to_reference;
  for (std::size_t f = 0; f < sequence.frames.size(); ++f) {
    const std::optional<Rigid3> stylus_to_tracker = sequence.OkTransform(f, "StylusToTracker");
    const std::optional<Rigid3> reference_to_tracker =
        sequence.OkTransform(f, "ReferenceToTracker");
    TimedPose pose;
    pose.timestamp_s = sequence.frames[f].timestamp_s;
    if (stylus_to_tracker && reference_to_tracker) {
      pose.status = PoseStatus::kOk;
      pose.transform = reference_to_tracker->inverse(Eigen::Isometry) * *stylus_to_tracker;
    } else {
      pose.status = PoseStatus::kMissing;
    }
    stylus_to_reference.push_back(pose);
  }
  for (PivotMethod method : {PivotMethod::kAlgebraic, PivotMethod::kSphereFit, PivotMethod::kRansac,
                             PivotMethod::kSigmaRejection}) {
    for (bool refine : {false, true}) {
      SCOPED_TRACE(std::string(ToString(method)) + (refine ? " + Ceres" : ""));
      try {
        const PivotResult r = CalibratePivot(stylus_to_reference, Options(method, refine));
        EXPECT_FALSE(r.confident()) << "tip " << r.tip_in_tool_mm.transpose() << " rms " << r.rms_mm
                                    << " inliers " << r.inlier_count;
        EXPECT_FALSE(r.quality_reason.empty());
      } catch (const RefusedInput& refused) {
        SUCCEED() << refused.what();
      }
    }
  }
}

}  // namespace
}  // namespace ostnav::calibration
