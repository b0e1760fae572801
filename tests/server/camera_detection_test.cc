// AprilTag detection and single-tag pose on rendered images against the renderer's ground truth.

#include "camera_test_support.h"
#include "server/devices/camera/tag_detector.h"
#include "server/devices/camera/tag_pose.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <map>

namespace ostnav {
namespace {

using camera_test::IntrinsicsOf;
using camera_test::TestCamera;
using camera_test::TiltedPose;
using camera_test::View;

sim::SimTagBody OneTag(int id, double size_mm, const Rigid3& tag_to_camera) {
  sim::SimTagBody body;
  body.name = "Tag";
  body.tags.push_back({id, size_mm, Rigid3::Identity()});
  body.body_to_camera = tag_to_camera;
  return body;
}

TEST(CameraDetection, FindsEveryTagWithItsIdAndSubPixelCorners) {
  sim::TagRenderer renderer(TestCamera());
  std::vector<sim::SimTagBody> bodies;
  int id = 0;
  for (double x : {-120.0, 0.0, 120.0})
    for (double y : {-80.0, 80.0})
      bodies.push_back(
          OneTag(id++ * 37, 40, TiltedPose(500 + x, 25 + y / 8, x + y, Eigen::Vector3d(x, y, 0))));
  sim::RenderOptions options;
  options.seed = 7;
  const sim::RenderedFrame frame = renderer.Render(bodies, options);
  server::TagDetector detector;
  const std::vector<server::TagDetection> found = detector.Detect(View(frame.image));
  ASSERT_EQ(found.size(), bodies.size());
  double sum2 = 0, raw_sum2 = 0;
  int n = 0;
  for (const server::TagDetection& d : found) {
    const sim::TagTruth* truth = nullptr;
    for (const auto& t : frame.tags)
      if (t.id == d.id) truth = &t;
    ASSERT_NE(truth, nullptr) << "id " << d.id << " was not rendered";
    EXPECT_EQ(d.hamming, 0);
    for (int k = 0; k < 4; ++k) {
      sum2 += (d.corners_px[k] - truth->corners_px[k]).squaredNorm();
      raw_sum2 +=
          (d.corners_px[k] + Eigen::Vector2d(0.5, 0.5) - truth->corners_px[k]).squaredNorm();
      ++n;
    }
  }
  const double rms = std::sqrt(sum2 / n);
  const double raw_rms = std::sqrt(raw_sum2 / n);
  std::printf("corner RMS %.3f px (library convention without the 0.5 px fix: %.3f px)\n", rms,
              raw_rms);
  EXPECT_LT(rms, 0.15);     // tags 40 mm at 380-620 mm, tilted 15-35 degrees
  EXPECT_GT(raw_rms, 0.6);  // the +0.5 px convention is real
}

TEST(CameraDetection, PoseErrorVersusDistanceAndTilt) {
  const sim::SimCamera camera = TestCamera();
  sim::TagRenderer renderer(camera);
  const server::CameraIntrinsics intrinsics = IntrinsicsOf(camera);
  server::TagDetector detector;
  std::printf(
      "distance_mm tilt_deg  translation_err_mm rotation_err_deg  ambiguous (40 mm tag, "
      "median of the resolved of 8)\n");
  for (double distance : {300.0, 500.0, 800.0}) {
    for (double tilt : {15.0, 30.0, 45.0}) {
      std::vector<double> t_err, r_err;
      int ambiguous = 0;
      for (int k = 0; k < 8; ++k) {
        const Rigid3 truth = TiltedPose(distance, tilt, 45.0 * k);
        sim::RenderOptions options;
        options.seed = 100 + k;
        const sim::RenderedFrame frame = renderer.Render({OneTag(3, 40, truth)}, options);
        const auto found = detector.Detect(View(frame.image));
        ASSERT_EQ(found.size(), 1u) << distance << " mm, " << tilt << " deg";
        const std::vector<Eigen::Vector2d> distorted(found[0].corners_px.begin(),
                                                     found[0].corners_px.end());
        const auto ideal = server::UndistortPixels(intrinsics, distorted);
        const server::TagPose pose =
            server::EstimateTagPose({ideal[0], ideal[1], ideal[2], ideal[3]}, 40, intrinsics);
        if (pose.choice == server::TagPoseChoice::kAmbiguous) {
          ++ambiguous;
          continue;
        }
        t_err.push_back(camera_test::TranslationError(pose.best.tag_to_camera, truth));
        r_err.push_back(camera_test::RotationErrorDeg(pose.best.tag_to_camera, truth));
        // A resolved pose is never the flipped one (the flip is tens of degrees away).
        EXPECT_LT(r_err.back(), 5.0) << distance << " mm, " << tilt << " deg, view " << k;
      }
      ASSERT_GE(t_err.size(), 4u) << distance << " mm, " << tilt << " deg";
      if (tilt >= 30) {
        EXPECT_EQ(ambiguous, 0) << distance << " mm, " << tilt << " deg";
      }
      std::sort(t_err.begin(), t_err.end());
      std::sort(r_err.begin(), r_err.end());
      const double t_median = t_err[t_err.size() / 2], r_median = r_err[r_err.size() / 2];
      std::printf("%11.0f %8.0f  %18.3f %16.3f  %9d\n", distance, tilt, t_median, r_median,
                  ambiguous);
      // Depth error grows with distance squared (a 40 mm tag is 31 px at 800 mm).
      EXPECT_LT(t_median, 0.5 + 2.0 * std::pow(distance / 500.0, 2));
      EXPECT_LT(r_median, 1.5);
    }
  }
}

// Took the wrong of the two IPPE branches: the other solution is nearer the truth.
// A lone solution (both starts refined to one minimum) is wrong if it is off by more than the
// flip's angle would be at this tilt.
bool WrongBranch(const server::TagPose& pose, const Rigid3& truth) {
  if (!pose.second) return camera_test::RotationErrorDeg(pose.best.tag_to_camera, truth) > 6.0;
  return camera_test::RotationErrorDeg(pose.best.tag_to_camera, truth) >
         camera_test::RotationErrorDeg(pose.second->tag_to_camera, truth);
}

TEST(CameraDetection, NearFrontalFlipIsFlaggedOrResolvedByThePreviousPose) {
  const sim::SimCamera camera = TestCamera();
  sim::TagRenderer renderer(camera);
  const server::CameraIntrinsics intrinsics = IntrinsicsOf(camera);
  server::TagDetector detector;
  int wrong_unflagged = 0, ambiguous = 0, wrong_with_previous = 0, resolved_with_previous = 0;
  constexpr int kViews = 16;
  for (int k = 0; k < kViews; ++k) {
    // Nearly frontal: the two IPPE solutions reproject almost alike.
    const Rigid3 truth = TiltedPose(600, 4, 22.5 * k, Eigen::Vector3d(40, -30, 0));
    sim::RenderOptions options;
    options.seed = 300 + k;
    const sim::RenderedFrame frame = renderer.Render({OneTag(7, 30, truth)}, options);
    const auto found = detector.Detect(View(frame.image));
    ASSERT_EQ(found.size(), 1u);
    const std::vector<Eigen::Vector2d> distorted(found[0].corners_px.begin(),
                                                 found[0].corners_px.end());
    const auto ideal = server::UndistortPixels(intrinsics, distorted);
    const std::array<Eigen::Vector2d, 4> corners = {ideal[0], ideal[1], ideal[2], ideal[3]};
    const server::TagPose alone = server::EstimateTagPose(corners, 30, intrinsics);
    if (alone.choice == server::TagPoseChoice::kAmbiguous) {
      ++ambiguous;
    } else if (WrongBranch(alone, truth)) {
      ++wrong_unflagged;
    }
    // The previous frame's pose (1 degree and 1 mm off, as after 33 ms of motion).
    const Rigid3 previous = FromRotationVector(Eigen::Vector3d(0, 0.017, 0), {1, 0, 0}) * truth;
    const server::TagPose tracked = server::EstimateTagPose(corners, 30, intrinsics, {}, previous);
    if (tracked.choice != server::TagPoseChoice::kAmbiguous) {
      ++resolved_with_previous;
      if (WrongBranch(tracked, truth)) ++wrong_with_previous;
    }
  }
  std::printf(
      "near frontal (4 deg), 30 mm tag at 600 mm: %d views; alone %d ambiguous, %d on "
      "the wrong branch unflagged; with the previous pose %d resolved, %d wrong\n",
      kViews, ambiguous, wrong_unflagged, resolved_with_previous, wrong_with_previous);
  EXPECT_EQ(wrong_with_previous, 0);
  EXPECT_GT(ambiguous, 0);  // the flip is real here, and flagged rather than guessed
  // The previous pose settles views the error ratio could not.
  EXPECT_GT(resolved_with_previous, kViews - ambiguous);
  EXPECT_LE(wrong_unflagged, 1);
}

}  // namespace
}  // namespace ostnav
