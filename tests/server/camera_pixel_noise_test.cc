// Calibrating a camera's corner noise (pixel_noise_px) without ground truth, from the residuals
// of its own pose fits (server/devices/camera/pixel_noise_estimator.h), and the honesty of the
// pose covariance it gives (issue 6: covariance honesty):
//   - on corners with exact Gaussian noise the estimator recovers the noise, for four-tag bodies
//     and single tags (where the degrees of freedom matter most: 2 of 8);
//   - on rendered images (sim/camera, seeded) the camera device measures it from its fits within
//     15 % of the corners' true error, and with that value the pose NEES over fresh renders is
//     in [4, 9] (expected 6) for single tags and for the four-tag plate, whose rotation and
//     position parts are each near 3: the detector's error common to all corners of a view, which
//     no residual sees, is in the covariance apart (reprojection_covariance.h, below);
//   - with more blur the measured value stays conservative: never below the true corner error by
//     more than 10 %, NEES within about the same bands;
//   - the measured value's 95 % interval holds the true value in about 95 % of seeded repeats.

#include "camera_plate.h"
#include "camera_test_support.h"
#include "core/pose_covariance.h"
#include "server/devices/camera/body_pose.h"
#include "server/devices/camera/camera_device.h"
#include "server/devices/camera/pixel_noise_estimator.h"
#include "server/devices/camera/tag_detector.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

namespace ostnav {
namespace {

using camera_test::IntrinsicsOf;
using camera_test::Nees;
using camera_test::NoisyDetections;
using camera_test::PlateLayout;
using camera_test::SimBodyOf;
using camera_test::TestCamera;
using camera_test::TiltedPose;

// One tag of the plate as a body of its own (its frame is the tag's).
TagLayout SingleTagLayout(const TagPlacement& tag) {
  TagLayout layout;
  layout.body = "Tag";
  TagPlacement alone = tag;
  alone.tag_to_body = Rigid3::Identity();
  layout.tags.push_back(alone);
  return layout;
}

TEST(CameraPixelNoise, RecoversAKnownGaussianCornerNoiseForPlatesAndSingleTags) {
  const sim::TagRenderer camera(TestCamera());
  const server::CameraIntrinsics intrinsics = IntrinsicsOf(TestCamera());
  const TagLayout plate = PlateLayout();
  const TagLayout tag = SingleTagLayout(plate.tags[0]);
  constexpr double kSigmaPx = 0.15;
  std::mt19937_64 rng(606);
  std::uniform_real_distribution<double> tilt(15, 50), azimuth(0, 360), distance(350, 900);
  server::PixelNoiseEstimator from_plates, from_tags;
  for (int trial = 0; trial < 300; ++trial) {
    const Rigid3 truth = TiltedPose(distance(rng), tilt(rng), azimuth(rng));
    const auto plate_pose = server::EstimateBodyPose(
        plate, NoisyDetections(camera, plate, truth, kSigmaPx, rng), intrinsics);
    ASSERT_TRUE(plate_pose.has_value());
    from_plates.AddBodyPose(*plate_pose);
    const auto tag_pose = server::EstimateBodyPose(
        tag, NoisyDetections(camera, tag, truth, kSigmaPx, rng), intrinsics, {}, truth);
    ASSERT_TRUE(tag_pose.has_value());
    from_tags.AddBodyPose(*tag_pose);
  }
  const server::PixelNoiseEstimate plates = from_plates.Estimate();
  const server::PixelNoiseEstimate tags = from_tags.Estimate();
  std::printf("exact noise %.3f px: plates %s; single tags %s\n", kSigmaPx,
              server::DescribePixelNoise(plates).c_str(), server::DescribePixelNoise(tags).c_str());
  // Plates: 300 x 26 dof, the estimate's sd 0.8 %; single tags: 300 x 2 dof, sd 2.9 %.
  ASSERT_TRUE(plates.usable);
  EXPECT_DOUBLE_EQ(plates.degrees_of_freedom, 300 * 26);
  EXPECT_NEAR(plates.sigma_px, kSigmaPx, 0.03 * kSigmaPx);
  EXPECT_LT(plates.low_px, kSigmaPx);
  EXPECT_GT(plates.high_px, kSigmaPx);
  ASSERT_TRUE(tags.usable);
  EXPECT_DOUBLE_EQ(tags.degrees_of_freedom, 300 * 2);
  EXPECT_NEAR(tags.sigma_px, kSigmaPx, 0.1 * kSigmaPx);
  EXPECT_LT(tags.low_px, kSigmaPx);
  EXPECT_GT(tags.high_px, kSigmaPx);
}

TEST(CameraPixelNoise, NothingToEstimateFromIsNotUsableAndAmbiguousOrBadFitsAreIgnored) {
  server::PixelNoiseEstimator estimator;
  server::PixelNoiseEstimate empty = estimator.Estimate();
  EXPECT_FALSE(empty.usable);
  EXPECT_EQ(empty.sigma_px, 0);
  EXPECT_NE(server::DescribePixelNoise(empty).find("not measured yet"), std::string::npos);

  server::BodyPose ambiguous;
  ambiguous.tag_ids = {3};
  ambiguous.reprojection_px = 5;
  ambiguous.ambiguous = true;
  estimator.AddBodyPose(ambiguous);
  estimator.AddFit(3, 0.1);  // fewer corners than a tag
  estimator.AddFit(8, NAN);  // not a number
  estimator.AddFit(8, -1);   // not an RMS
  EXPECT_EQ(estimator.Estimate().fits, 0);

  for (int k = 0; k < 10; ++k) estimator.AddFit(16, 0.1);  // 10 x 26 dof
  const server::PixelNoiseEstimate few = estimator.Estimate();
  EXPECT_EQ(few.fits, 10);
  EXPECT_TRUE(few.usable);
  EXPECT_NEAR(few.sigma_px, 0.1 * std::sqrt(16.0 / 26.0), 1e-12);
  EXPECT_LT(few.low_px, few.sigma_px);
  EXPECT_GT(few.high_px, few.sigma_px);
}

// The 95 % interval's coverage: views whose corner noise differs from view to view (as distance,
// tilt and blur make it), sd drawn per view log-uniformly in [0.04, 0.2] px, exact Gaussian
// corners within a view. The true value, the one the estimate converges to, is sqrt(E[sd^2]).
// Over 300 seeded repeats of 10 views each the interval holds it in 282 (94 %; the binomial sd
// of that count is 1.3 %; seeds 11 and 99 gave 279 and 278);
// the interval that counts every coordinate as independent holds it in 119 (40 %).
TEST(CameraPixelNoise, TheIntervalHoldsTheTrueNoiseInAbout95PercentOfRepeats) {
  const sim::TagRenderer camera(TestCamera());
  const server::CameraIntrinsics intrinsics = IntrinsicsOf(TestCamera());
  const TagLayout plate = PlateLayout();
  constexpr double kLowPx = 0.04, kHighPx = 0.2;
  // E[sd^2] for log sd uniform in [log a, log b]: (b^2 - a^2) / (2 log(b / a)).
  const double true_px =
      std::sqrt((kHighPx * kHighPx - kLowPx * kLowPx) / (2 * std::log(kHighPx / kLowPx)));
  std::mt19937_64 rng(2718);
  std::uniform_real_distribution<double> tilt(15, 50), azimuth(0, 360), distance(350, 900);
  std::uniform_real_distribution<double> log_sd(std::log(kLowPx), std::log(kHighPx));
  constexpr int kRepeats = 300, kViews = 10;
  int covered = 0, covered_if_independent = 0;
  double width_sum = 0;
  for (int repeat = 0; repeat < kRepeats; ++repeat) {
    server::PixelNoiseEstimator estimator;
    double sum_squares = 0;  // for the interval that counts coordinates as independent
    for (int view = 0; view < kViews; ++view) {
      const Rigid3 truth = TiltedPose(distance(rng), tilt(rng), azimuth(rng));
      const double sd_px = std::exp(log_sd(rng));
      const auto pose = server::EstimateBodyPose(
          plate, NoisyDetections(camera, plate, truth, sd_px, rng), intrinsics);
      ASSERT_TRUE(pose.has_value());
      estimator.AddBodyPose(*pose);
      sum_squares += 16 * pose->reprojection_px * pose->reprojection_px;
    }
    const server::PixelNoiseEstimate e = estimator.Estimate();
    ASSERT_EQ(e.views, kViews);
    ASSERT_LE(e.effective_degrees_of_freedom, e.degrees_of_freedom);
    if (e.low_px <= true_px && true_px <= e.high_px) ++covered;
    width_sum += (e.high_px - e.low_px) / e.sigma_px;
    // Chi-square with all kViews * 26 dof (Wilson-Hilferty), as before the views were counted.
    const double nu = e.degrees_of_freedom, a = 2.0 / (9.0 * nu);
    const auto q = [&](double z) { return nu * std::pow(1 - a + z * std::sqrt(a), 3); };
    if (std::sqrt(sum_squares / q(1.96)) <= true_px && true_px <= std::sqrt(sum_squares / q(-1.96)))
      ++covered_if_independent;
  }
  std::printf(
      "true %.4f px: the interval holds it in %d of %d repeats (%d if every coordinate counted "
      "as independent); mean width %.0f %% of the estimate\n",
      true_px, covered, kRepeats, covered_if_independent, 100 * width_sum / kRepeats);
  EXPECT_GE(covered, 0.91 * kRepeats);
  EXPECT_LE(covered, 0.985 * kRepeats);
  EXPECT_LT(covered_if_independent, 0.8 * kRepeats);
}

// A body that stays still repeats one view's error: its frames are one view, which says nothing
// about how views spread (interval [0, inf]); moving it makes new views.
TEST(CameraPixelNoise, FramesOfABodyThatStaysStillAreOneView) {
  server::BodyPose pose;
  pose.tag_ids = {10, 11, 12, 13};
  pose.body_to_camera = TiltedPose(500, 20, 30);
  server::PixelNoiseEstimator estimator;
  for (int frame = 0; frame < 50; ++frame) {
    pose.reprojection_px = 0.08 + 0.001 * (frame % 3);
    pose.body_to_camera.translation().x() = 0.01 * (frame % 5);  // jitter, not motion
    estimator.AddBodyPose(pose);
  }
  server::PixelNoiseEstimate still = estimator.Estimate();
  EXPECT_EQ(still.fits, 50);
  EXPECT_EQ(still.views, 1);
  EXPECT_TRUE(still.usable);  // 1300 dof: the value is fine, how sure it is is not known
  EXPECT_NEAR(still.sigma_px, 0.081 * std::sqrt(16.0 / 26.0), 0.001);
  EXPECT_EQ(still.low_px, 0);
  EXPECT_TRUE(std::isinf(still.high_px));
  for (int k = 1; k <= 5; ++k) {
    pose.body_to_camera = TiltedPose(500 + 20 * k, 20 + 3 * k, 30);
    pose.reprojection_px = 0.06 + 0.01 * k;
    estimator.AddBodyPose(pose);
  }
  const server::PixelNoiseEstimate moved = estimator.Estimate();
  EXPECT_EQ(moved.views, 6);
  EXPECT_LT(moved.low_px, moved.sigma_px);
  EXPECT_GT(moved.high_px, moved.sigma_px);
  EXPECT_TRUE(std::isfinite(moved.high_px));
}

// Rendered views of the plate at random poses, each with its truth and what the detector saw.
struct RenderedView {
  Rigid3 truth = Rigid3::Identity();
  sim::RenderedFrame frame;
  std::vector<server::TagDetection> detections;
};

class PlateViews {
 public:
  PlateViews(double blur_px, unsigned seed) : renderer_(TestCamera()), rng_(seed), blur_(blur_px) {}

  RenderedView Next() {
    std::uniform_real_distribution<double> tilt(10, 45), azimuth(0, 360), distance(400, 750);
    RenderedView view;
    view.truth = TiltedPose(distance(rng_), tilt(rng_), azimuth(rng_));
    sim::RenderOptions options;
    options.blur_sigma_px = blur_;
    options.seed = static_cast<unsigned>(rng_());
    view.frame = renderer_.Render({SimBodyOf(plate_, view.truth)}, options);
    view.detections = detector_.Detect(camera_test::View(view.frame.image));
    return view;
  }
  const TagLayout& plate() const { return plate_; }

 private:
  TagLayout plate_ = PlateLayout();
  sim::TagRenderer renderer_;
  server::TagDetector detector_;
  std::mt19937_64 rng_;
  double blur_;
};

// Accumulates the true corner error (against the renderer's truth) of detections.
struct CornerTruth {
  double sum_squares = 0;
  int coordinates = 0;
  void Add(const RenderedView& view) {
    for (const auto& d : view.detections)
      for (const auto& t : view.frame.tags)
        if (t.id == d.id)
          for (int c = 0; c < 4; ++c) {
            sum_squares += (d.corners_px[c] - t.corners_px[c]).squaredNorm();
            mean_error += d.corners_px[c] - t.corners_px[c];
            coordinates += 2;
          }
  }
  Eigen::Vector2d mean_error = Eigen::Vector2d::Zero();  // summed; Mean() divides
  double Rms() const { return std::sqrt(sum_squares / std::max(1, coordinates)); }
  // The error common to every corner: no residual can see it (it is a principal point error).
  Eigen::Vector2d Mean() const { return 2.0 * mean_error / std::max(1, coordinates); }
};

// Mean NEES over fresh views of the plate and of each of its tags alone, with a pixel noise.
struct NeesResult {
  double plate = 0, single = 0;
  double plate_rotation = 0;  // the rotation part alone (3 degrees of freedom)
  double plate_position = 0;  // the position part alone (3 degrees of freedom)
  int plates = 0, singles = 0, flips = 0;
};
NeesResult MeanNees(PlateViews& views, int count, double sigma_px) {
  const server::CameraIntrinsics intrinsics = IntrinsicsOf(TestCamera());
  server::BodyPoseOptions options;
  options.tag.sigma_px = sigma_px;
  NeesResult result;
  for (int k = 0; k < count; ++k) {
    const RenderedView view = views.Next();
    const auto pose = server::EstimateBodyPose(views.plate(), view.detections, intrinsics, options);
    if (pose && !pose->ambiguous) {
      const double nees = Nees(view.truth, pose->body_to_camera, pose->covariance);
      result.plate += nees;
      const PoseTangent xi = Se3Log(view.truth * pose->body_to_camera.inverse());
      const Eigen::Vector3d rotation = xi.head<3>();
      result.plate_rotation +=
          rotation.dot(pose->covariance.topLeftCorner<3, 3>().ldlt().solve(rotation));
      const Eigen::Vector3d position = xi.tail<3>();
      result.plate_position +=
          position.dot(pose->covariance.bottomRightCorner<3, 3>().ldlt().solve(position));
      ++result.plates;
    }
    for (const TagPlacement& placement : views.plate().tags) {
      const TagLayout alone = SingleTagLayout(placement);
      const auto tag = server::EstimateBodyPose(alone, view.detections, intrinsics, options);
      if (!tag || tag->ambiguous) continue;  // not trusted, so not presented: not judged here
      const Rigid3 tag_truth = view.truth * placement.tag_to_body;
      // A flip taken wrongly is a gross error, not noise (tag_pose.h); counted apart.
      if (camera_test::RotationErrorDeg(tag->body_to_camera, tag_truth) > 5) {
        ++result.flips;
        continue;
      }
      result.single += Nees(tag_truth, tag->body_to_camera, tag->covariance);
      ++result.singles;
    }
  }
  if (result.plates) result.plate /= result.plates;
  if (result.plates) result.plate_rotation /= result.plates;
  if (result.plates) result.plate_position /= result.plates;
  if (result.singles) result.single /= result.singles;
  return result;
}

// The device is driven frame by frame through Process here, so its own source never runs.
class NoFrames : public server::CameraFrameSource {
 public:
  std::optional<server::CameraImage> Next() override { return std::nullopt; }
  bool Finished() const override { return true; }
};

// The camera device measures its corner noise from the fits of the frames it processes.
server::PixelNoiseEstimate MeasureWithTheDevice(PlateViews& views, int count, CornerTruth& truth) {
  server::CameraDeviceOptions options;
  options.intrinsics = IntrinsicsOf(TestCamera());
  options.bodies = {views.plate()};
  options.roi.enabled = false;  // the views jump around: search every frame in full
  server::CameraDevice device(options, std::make_unique<NoFrames>());
  for (int k = 0; k < count; ++k) {
    const RenderedView view = views.Next();
    truth.Add(view);
    server::CameraImage image;
    image.width = view.frame.image.width;
    image.height = view.frame.image.height;
    image.pixels = view.frame.image.pixels;
    image.timestamp_s = k;  // a second apart: no previous pose steers a flip
    device.Process(image);
  }
  return device.MeasuredPixelNoise();
}

// What the renders show (seeded, so these are the numbers each run): the measured noise is within
// 10 % of the corners' true RMS error, and single-tag poses are honest with it (NEES 5.3). Every
// corner of a view also shares an error, printed as "common": the apriltag library's (it is there
// with no blur and no noise, shrinks at decimation 1, and the renderer's pixel convention checks
// to 0.001 px), about (-0.02, -0.02) px on average with a per-view sd of 0.03 px at blur 0.4-0.8.
// No residual sees it, and with 16 corners the plate's lateral position is fine enough for it to
// matter: without the covariance's shared-offset term (kDetectorSharedOffsetPx) the plate's NEES
// was 11.2 (rotation 3.3, position 8.4 of 3), with it 6.3 (3.3, 3.3). So the plate's band is the
// single tag's, [4, 9], and its position part is held to [2, 4.5] (expected 3).
TEST(CameraPixelNoise, MeasuredOnRenderedImagesItGivesAnHonestPoseCovariance) {
  PlateViews views(/*blur_px=*/0.8, /*seed=*/4242);
  CornerTruth truth;
  const server::PixelNoiseEstimate measured = MeasureWithTheDevice(views, 30, truth);
  ASSERT_TRUE(measured.usable) << server::DescribePixelNoise(measured);
  const NeesResult calibrated = MeanNees(views, 60, measured.sigma_px);
  // The shipped default for comparison, on the same views (exact: NEES scales as 1 / sigma^2).
  const double default_px = 0.25;
  const double scale = std::pow(measured.sigma_px / default_px, 2);
  std::printf(
      "blur 0.8: measured %s, true corner RMS %.3f px (common %.3f %.3f px); mean NEES (6) "
      "plate %.2f (rotation %.2f, position %.2f of 3; %d), single tags %.2f (%d, %d wrong "
      "flips); with the "
      "default %.2f px: plate %.2f, single %.2f\n",
      server::DescribePixelNoise(measured).c_str(), truth.Rms(), truth.Mean().x(), truth.Mean().y(),
      calibrated.plate, calibrated.plate_rotation, calibrated.plate_position, calibrated.plates,
      calibrated.single, calibrated.singles, calibrated.flips, default_px, calibrated.plate * scale,
      calibrated.single * scale);
  EXPECT_GT(measured.sigma_px, 0.85 * truth.Rms());
  EXPECT_LT(measured.sigma_px, 1.15 * truth.Rms());
  ASSERT_GT(calibrated.plates, 55);
  ASSERT_GT(calibrated.singles, 150);
  EXPECT_LE(calibrated.flips, calibrated.singles / 50);
  EXPECT_GT(calibrated.single, 4.0);
  EXPECT_LT(calibrated.single, 9.0);
  EXPECT_GT(calibrated.plate, 4.0);
  EXPECT_LT(calibrated.plate, 9.0);
  EXPECT_GT(calibrated.plate_rotation, 2.0);
  EXPECT_LT(calibrated.plate_rotation, 5.0);
  EXPECT_GT(calibrated.plate_position, 2.0);
  EXPECT_LT(calibrated.plate_position, 4.5);
  // The default is far too pessimistic here: it would waste the camera in the fusion.
  EXPECT_LT(calibrated.single * scale, 1.5);
}

// Blur makes corners worse and their errors larger than the residuals alone would show only if
// the estimator missed them: it does not. Measured never below the true RMS by more than 10 %;
// NEES not above the bands of the test above, but for the plate at blur 2.5 px, where the
// detector's shared error grows to about (0.05, 0.02) px, beyond the 0.03 px floor measured at
// blur 0.4-0.8: NEES 8.7 there (position 6.7 of 3), so the plate is held below 10 here.
TEST(CameraPixelNoise, WithMoreBlurTheMeasuredNoiseStaysConservative) {
  for (const double blur_px : {0.4, 1.5, 2.5}) {
    PlateViews views(blur_px, 900 + static_cast<unsigned>(10 * blur_px));
    CornerTruth truth;
    const server::PixelNoiseEstimate measured = MeasureWithTheDevice(views, 20, truth);
    ASSERT_TRUE(measured.usable) << server::DescribePixelNoise(measured);
    const NeesResult nees = MeanNees(views, 30, measured.sigma_px);
    std::printf(
        "blur %.1f: measured %s, true corner RMS %.3f px (common %.3f %.3f px); mean NEES (6) "
        "plate %.2f (rotation %.2f, position %.2f of 3; %d), single tags %.2f (%d, %d wrong "
        "flips)\n",
        blur_px, server::DescribePixelNoise(measured).c_str(), truth.Rms(), truth.Mean().x(),
        truth.Mean().y(), nees.plate, nees.plate_rotation, nees.plate_position, nees.plates,
        nees.single, nees.singles, nees.flips);
    EXPECT_GT(measured.sigma_px, 0.9 * truth.Rms()) << "blur " << blur_px;
    ASSERT_GT(nees.plates, 15) << "blur " << blur_px;
    ASSERT_GT(nees.singles, 40) << "blur " << blur_px;
    EXPECT_LT(nees.plate, 10.0) << "blur " << blur_px;
    EXPECT_LT(nees.plate_rotation, 5.0) << "blur " << blur_px;
    EXPECT_LT(nees.single, 9.0) << "blur " << blur_px;
  }
}

}  // namespace
}  // namespace ostnav
