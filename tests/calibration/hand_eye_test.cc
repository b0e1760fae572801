// Hand-eye (AX = YB) from simulated pose pairs: a body about 1.2 m from a Vicra-like tracker
// (0.1 degree, 0.25 mm per pose) and a camera (0.3 degree, 0.3 mm across and 1.5 mm along its
// axis), turned up to 35 degrees about every axis; also with the camera's noise as a rotation
// about the camera. CameraToTracker and TagsToMarkers against the truth; Ceres against the closed
// form on clean data and on data with outliers; refused degenerate motion.
#include "calibration/hand_eye.h"
#include "core/refused_input.h"

#include <gtest/gtest.h>

#include <iostream>
#include <optional>
#include <random>
#include <vector>

namespace ostnav::calibration {
namespace {

const Rigid3 kTagsToMarkers =
    FromRotationVector(Eigen::Vector3d(0.1, -0.2, 1.5), Eigen::Vector3d(30, -15, 40));
const Rigid3 kCameraToTracker =
    FromRotationVector(Eigen::Vector3d(0.3, 2.6, -0.2), Eigen::Vector3d(450, -120, -1350));

// The pose with a random rotation of `sigma_deg` per axis about its own origin, and a random
// shift of `sigma_mm` per axis of the frame it maps into.
Rigid3 Jitter(std::mt19937& rng, const Rigid3& pose, double sigma_deg,
              const Eigen::Vector3d& sigma_mm) {
  std::normal_distribution<double> n(0, 1);
  Rigid3 noisy = pose;
  noisy.linear() =
      FromRotationVector(RadiansFromDegrees(sigma_deg) * Eigen::Vector3d(n(rng), n(rng), n(rng)))
          .linear() *
      pose.linear();
  noisy.translation() +=
      Eigen::Vector3d(sigma_mm.x() * n(rng), sigma_mm.y() * n(rng), sigma_mm.z() * n(rng));
  return noisy;
}

struct Options {
  int poses = 60;
  double turn_deg = 35;   // per axis
  bool one_axis = false;  // turn about the body's z only
  double outliers = 0;    // fraction of camera poses with a gross error
  bool noise = true;
  // The camera's noise as a tag body's pose fit has it: a small rotation about the camera
  // itself (0.1 degree per axis), which moves the tags across the view by its lever arm, and
  // 0.3 mm per axis; the tracker's 0.006 degree and 0.1 mm. (The isotropic default weighs
  // rotation and translation as the old fixed sigmas did.)
  bool rotation_about_camera = false;
  unsigned seed = 1;
};

std::vector<HandEyePose> Simulate(const Options& o) {
  std::mt19937 rng(o.seed);
  std::uniform_real_distribution<double> unit(-1, 1);
  std::uniform_real_distribution<double> chance(0, 1);
  std::vector<HandEyePose> poses;
  for (int i = 0; i < o.poses; ++i) {
    const Eigen::Vector3d turn =
        o.one_axis
            ? Eigen::Vector3d(0, 0, RadiansFromDegrees(o.turn_deg * unit(rng)))
            : RadiansFromDegrees(o.turn_deg) * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
    HandEyePose pose;
    pose.markers_to_tracker = FromRotationVector(
        turn, Eigen::Vector3d(100 * unit(rng), 100 * unit(rng), -1200 + 100 * unit(rng)));
    pose.tags_to_camera = kCameraToTracker.inverse() * pose.markers_to_tracker * kTagsToMarkers;
    if (o.noise && o.rotation_about_camera) {
      std::normal_distribution<double> n(0, 1);
      auto about_origin = [&](double sigma_rad, double sigma_mm) {
        return FromRotationVector(sigma_rad * Eigen::Vector3d(n(rng), n(rng), n(rng)),
                                  sigma_mm * Eigen::Vector3d(n(rng), n(rng), n(rng)));
      };
      pose.markers_to_tracker = about_origin(1e-4, 0.1) * pose.markers_to_tracker;
      pose.tags_to_camera = about_origin(1.7e-3, 0.3) * pose.tags_to_camera;
    } else if (o.noise) {
      pose.markers_to_tracker =
          Jitter(rng, pose.markers_to_tracker, 0.1, Eigen::Vector3d::Constant(0.25));
      pose.tags_to_camera = Jitter(rng, pose.tags_to_camera, 0.3, Eigen::Vector3d(0.3, 0.3, 1.5));
    }
    // A gross camera error: the pose of a wrongly resolved tag flip, 15 degrees and 12 mm off.
    if (chance(rng) < o.outliers)
      pose.tags_to_camera =
          FromRotationVector(RadiansFromDegrees(15) * Eigen::Vector3d(unit(rng), 1, 0).normalized(),
                             Eigen::Vector3d(3, -2, 12)) *
          pose.tags_to_camera;
    poses.push_back(pose);
  }
  return poses;
}

struct Error {
  double mm = 0, deg = 0;
};
Error Compare(const Rigid3& estimate, const Rigid3& truth) {
  return {(estimate.translation() - truth.translation()).norm(),
          DegreesFromRadians(RotationAngleBetween(estimate.linear(), truth.linear()))};
}

TEST(HandEye, ExactPosesGiveTheTruth) {
  Options o;
  o.noise = false;
  const HandEyeResult r = CalibrateHandEye(Simulate(o));
  EXPECT_LT(Compare(r.camera_to_tracker, kCameraToTracker).mm, 1e-6);
  EXPECT_LT(Compare(r.tags_to_markers, kTagsToMarkers).mm, 1e-6);
  EXPECT_LT(Compare(r.closed_form_camera_to_tracker, kCameraToTracker).mm, 1e-6);
  const HandEyeMotionResult m = HandEyeFromMotions(Simulate(o));
  EXPECT_LT(Compare(m.tags_to_markers, kTagsToMarkers).mm, 1e-4);
  EXPECT_LT(Compare(m.camera_to_tracker, kCameraToTracker).mm, 1e-4);
}

TEST(HandEye, NoisyPosesGiveCameraToTrackerWithinTolerance) {
  Options o;
  o.seed = 2;
  const std::vector<HandEyePose> poses = Simulate(o);
  const HandEyeResult r = CalibrateHandEye(poses);
  const Error y = Compare(r.camera_to_tracker, kCameraToTracker);
  const Error x = Compare(r.tags_to_markers, kTagsToMarkers);
  const Error motion = Compare(HandEyeFromMotions(poses).camera_to_tracker, kCameraToTracker);
  std::cout << "noisy: CameraToTracker " << y.mm << " mm " << y.deg << " deg, TagsToMarkers "
            << x.mm << " mm " << x.deg << " deg; AX=XB " << motion.mm << " mm " << motion.deg
            << " deg; residual rms " << r.translation_rms_mm << " mm " << r.rotation_rms_deg
            << " deg, outliers " << r.outlier_count << "\n";
  EXPECT_LT(y.mm, 1.5);
  EXPECT_LT(y.deg, 0.2);  // 60 poses of 0.32 degrees per axis: about 0.07 degrees typical
  EXPECT_LT(x.mm, 1.0);
  EXPECT_LT(x.deg, 0.15);
  EXPECT_LE(r.outlier_count, 1);
  EXPECT_EQ(r.rotation_residual_deg.size(), poses.size());
}

TEST(HandEye, CeresBeatsTheClosedFormOnNoisyDataWithOutliers) {
  Options o;
  o.seed = 3;
  o.outliers = 0.12;
  const HandEyeResult r = CalibrateHandEye(Simulate(o));
  const Error refined = Compare(r.camera_to_tracker, kCameraToTracker);
  const Error closed = Compare(r.closed_form_camera_to_tracker, kCameraToTracker);
  std::cout << "outliers: refined " << refined.mm << " mm " << refined.deg << " deg; closed form "
            << closed.mm << " mm " << closed.deg << " deg; " << r.outlier_count
            << " outliers found\n";
  EXPECT_LT(refined.mm, 1.5);
  EXPECT_LT(refined.deg, 0.2);
  EXPECT_LT(refined.mm, closed.mm / 2);
  EXPECT_LT(refined.deg, closed.deg / 2);
  EXPECT_GE(r.outlier_count, 4);
}

// Clean pairs with the camera's noise about itself (the weighting of radians against millimetres
// that fixed sigmas got wrong here moved CameraToTracker from 0.8 to 5 mm off and flagged a sixth
// of the pairs): over 8 seeds of 30 poses the refinement is never worse than the closed form
// beyond the noise of one run (0.25 mm, 0.03 degree), better on average, and flags almost none.
TEST(HandEye, RefinementIsNeverWorseThanTheClosedFormOnCleanPairs) {
  double refined_mm = 0, closed_mm = 0, refined_deg = 0, closed_deg = 0;
  int outliers = 0;
  for (unsigned seed = 1; seed <= 8; ++seed) {
    Options o;
    o.poses = 30;
    o.seed = seed;
    o.rotation_about_camera = true;
    const HandEyeResult r = CalibrateHandEye(Simulate(o));
    ASSERT_TRUE(r.refined);
    const Error refined = Compare(r.camera_to_tracker, kCameraToTracker);
    const Error closed = Compare(r.closed_form_camera_to_tracker, kCameraToTracker);
    SCOPED_TRACE("seed " + std::to_string(seed));
    EXPECT_LE(refined.mm, closed.mm + 0.25);
    EXPECT_LE(refined.deg, closed.deg + 0.03);
    refined_mm += refined.mm / 8;
    closed_mm += closed.mm / 8;
    refined_deg += refined.deg / 8;
    closed_deg += closed.deg / 8;
    outliers += r.outlier_count;
  }
  std::cout << "clean, 8 seeds: refined " << refined_mm << " mm " << refined_deg
            << " deg; closed form " << closed_mm << " mm " << closed_deg << " deg; " << outliers
            << " of 240 pairs flagged\n";
  EXPECT_LT(refined_mm, closed_mm);
  EXPECT_LT(refined_deg, closed_deg);
  EXPECT_LE(outliers, 3);  // fixed sigmas flagged about a sixth of such pairs
}

// The same with 15 % gross camera errors: the refinement finds them and lands within the clean
// accuracy, the closed form is pulled away by them.
TEST(HandEye, RefinementBeatsTheClosedFormWithOutliersAboutTheCamera) {
  double refined_mm = 0, refined_deg = 0;
  for (unsigned seed = 1; seed <= 8; ++seed) {
    Options o;
    o.poses = 30;
    o.seed = seed;
    o.rotation_about_camera = true;
    o.outliers = 0.15;
    const HandEyeResult r = CalibrateHandEye(Simulate(o));
    const Error refined = Compare(r.camera_to_tracker, kCameraToTracker);
    const Error closed = Compare(r.closed_form_camera_to_tracker, kCameraToTracker);
    SCOPED_TRACE("seed " + std::to_string(seed));
    EXPECT_LT(refined.mm, closed.mm / 2);
    EXPECT_LT(refined.deg, closed.deg / 2);
    EXPECT_LT(refined.mm, 3.0);
    EXPECT_LT(refined.deg, 0.3);
    EXPECT_GE(r.outlier_count, 1);
    refined_mm += refined.mm / 8;
    refined_deg += refined.deg / 8;
  }
  std::cout << "15 % outliers, 8 seeds: refined " << refined_mm << " mm " << refined_deg
            << " deg on average\n";
  EXPECT_LT(refined_mm, 1.5);
  EXPECT_LT(refined_deg, 0.2);
}

TEST(HandEye, RefusesDegenerateMotion) {
  Options one_axis;
  one_axis.one_axis = true;
  try {
    CalibrateHandEye(Simulate(one_axis));
    FAIL() << "one-axis motion accepted";
  } catch (const RefusedInput& e) {
    EXPECT_NE(std::string(e.what()).find("one axis"), std::string::npos) << e.what();
  }
  Options still;
  still.turn_deg = 4;
  try {
    CalibrateHandEye(Simulate(still));
    FAIL() << "4-degree motion accepted";
  } catch (const RefusedInput& e) {
    EXPECT_NE(std::string(e.what()).find("turns by at most"), std::string::npos) << e.what();
  }
  Options few;
  few.poses = 4;
  EXPECT_THROW(CalibrateHandEye(Simulate(few)), RefusedInput);
  EXPECT_THROW(HandEyeFromMotions(Simulate(one_axis)), RefusedInput);
}

// The gap interpolated across is three of the tracker's periods (the median interval, which the
// times the body was out of sight do not move), never under 50 ms; and interpolation refuses a
// time between two samples farther apart than that.
TEST(HandEyeTimeAlignment, TheGapBridgedIsThreeTrackerPeriodsWithAFloor) {
  auto samples_at = [](double rate_hz, int count, int skip_from, int skip_count) {
    std::vector<TimedPose> samples;
    for (int i = 0; i < count; ++i) {
      if (i >= skip_from && i < skip_from + skip_count) continue;  // out of sight
      TimedPose sample;
      sample.transform =
          FromRotationVector(Eigen::Vector3d(0, 0, 0.01 * i), Eigen::Vector3d(1.0 * i, 0, 0));
      sample.status = PoseStatus::kOk;
      sample.timestamp_s = 100.0 + i / rate_hz;
      samples.push_back(sample);
    }
    return samples;
  };
  const HandEyeTimeOffsetOptions options;
  EXPECT_NEAR(TrackerMaxGapS(samples_at(20, 100, 0, 0), options), 0.15, 1e-9);
  EXPECT_NEAR(TrackerMaxGapS(samples_at(60, 100, 40, 30), options), 0.05, 1e-9);
  EXPECT_NEAR(TrackerMaxGapS(samples_at(400, 100, 0, 0), options), 0.05, 1e-12);  // the floor
  EXPECT_NEAR(TrackerMaxGapS({}, options), 0.05, 1e-12);

  // 20 Hz with samples 40..43 missing: 0.25 s between samples 39 and 44, beyond 0.15 s.
  const std::vector<TimedPose> gappy = samples_at(20, 100, 40, 4);
  const double gap_s = TrackerMaxGapS(gappy, options);
  EXPECT_FALSE(InterpolateTimedPose(gappy, 100.0 + 41.5 / 20, gap_s));
  // One missing (0.1 s between samples) is bridged: halfway, the pose halfway.
  const std::vector<TimedPose> short_gap = samples_at(20, 100, 40, 1);
  const std::optional<Rigid3> halfway = InterpolateTimedPose(short_gap, 100.0 + 40.0 / 20, gap_s);
  ASSERT_TRUE(halfway);
  EXPECT_NEAR(halfway->translation().x(), 40.0, 1e-9);
  EXPECT_NEAR(Eigen::AngleAxisd(halfway->linear()).angle(), 0.40, 1e-9);
}

}  // namespace
}  // namespace ostnav::calibration
