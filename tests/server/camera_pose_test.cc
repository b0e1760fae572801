// Multi-tag body pose, covariance honesty (NEES) and multi-camera fusion, on corners projected
// through the simulated camera with seeded Gaussian pixel noise (exact noise model), and on
// rendered images (real detector noise).

#include "camera_plate.h"
#include "camera_test_support.h"
#include "core/pose_covariance.h"
#include "server/devices/camera/body_pose.h"
#include "server/devices/camera/pose_fusion.h"
#include "server/devices/camera/reprojection_covariance.h"
#include "server/devices/camera/tag_detector.h"

#include <gtest/gtest.h>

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

TEST(CameraBodyPose, FourTagPlateIsAccurateAndItsCovarianceIsHonest) {
  const sim::TagRenderer camera(TestCamera());
  const server::CameraIntrinsics intrinsics = IntrinsicsOf(TestCamera());
  const TagLayout layout = PlateLayout();
  constexpr double kSigmaPx = 0.2;
  server::BodyPoseOptions options;
  options.tag.sigma_px = kSigmaPx;
  options.tag.shared_offset_px = 0;  // this noise model has no error shared by a view's corners
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> tilt(0, 50), azimuth(0, 360), distance(350, 900);
  double nees_sum = 0, t_err2 = 0;
  constexpr int kTrials = 400;
  for (int trial = 0; trial < kTrials; ++trial) {
    const Rigid3 truth = TiltedPose(distance(rng), tilt(rng), azimuth(rng));
    const auto detections = NoisyDetections(camera, layout, truth, kSigmaPx, rng);
    const auto pose = server::EstimateBodyPose(layout, detections, intrinsics, options);
    ASSERT_TRUE(pose.has_value());
    EXPECT_FALSE(pose->ambiguous);
    EXPECT_EQ(pose->tag_ids.size(), 4u);
    nees_sum += Nees(truth, pose->body_to_camera, pose->covariance);
    t_err2 += (pose->body_to_camera.translation() - truth.translation()).squaredNorm();
  }
  const double mean_nees = nees_sum / kTrials;
  std::printf("plate at 350-900 mm, sigma %.2f px: translation RMS %.3f mm, mean NEES %.2f (6)\n",
              kSigmaPx, std::sqrt(t_err2 / kTrials), mean_nees);
  // The mean of 400 chi-square(6) values has standard deviation sqrt(12 / 400) = 0.17.
  EXPECT_NEAR(mean_nees, 6.0, 0.7);
}

// The shared-offset term: shifting every ideal pixel of a view by d moves the refitted pose by
// A d (reprojection_covariance.h), so with no independent noise the covariance of a shift of
// covariance diag(s^2, s^2) is s^2 (A e_u e_u^T A^T + A e_v e_v^T A^T): checked against refits of
// shifted pixels, to 1 % of the largest entry.
TEST(CameraBodyPose, TheSharedOffsetTermIsThePoseChangeACommonPixelShiftCauses) {
  const sim::SimCamera sim_camera = TestCamera();
  server::CameraIntrinsics intrinsics = IntrinsicsOf(sim_camera);
  intrinsics.distortion.clear();  // ideal pixels are the projections
  const TagLayout layout = PlateLayout();
  std::vector<Eigen::Vector3d> object;
  for (const auto& tag : layout.tags)
    for (const Eigen::Vector3d& c : layout.CornersInBody(tag)) object.push_back(c);
  const Rigid3 truth = TiltedPose(550, 30, 40, Eigen::Vector3d(40, -25, 0));
  const auto project = [&](const Eigen::Vector2d& shift) {
    std::vector<Eigen::Vector2d> pixels;
    for (const Eigen::Vector3d& p : object) {
      const Eigen::Vector3d c = truth * p;
      pixels.emplace_back(intrinsics.fx * c.x() / c.z() + intrinsics.cx + shift.x(),
                          intrinsics.fy * c.y() / c.z() + intrinsics.cy + shift.y());
    }
    return pixels;
  };
  constexpr double kShiftPx = 0.05;
  PoseCovariance from_refits = PoseCovariance::Zero();
  for (const Eigen::Vector2d& shift :
       {Eigen::Vector2d(kShiftPx, 0), Eigen::Vector2d(0, kShiftPx)}) {
    const server::TagPoseSolution refit =
        server::RefinePose(object, project(shift), intrinsics, truth);
    const PoseTangent xi = Se3Log(refit.tag_to_camera * truth.inverse());  // refit = Exp(xi) truth
    from_refits += xi * xi.transpose();
  }
  const PoseCovariance predicted =
      server::ReprojectionCovariance(object, truth, intrinsics.fx, intrinsics.fy, 0,
                                     Eigen::Matrix2d::Identity() * kShiftPx * kShiftPx);
  EXPECT_LT((predicted - from_refits).cwiseAbs().maxCoeff(),
            0.01 * from_refits.cwiseAbs().maxCoeff())
      << "predicted\n"
      << predicted << "\nfrom refits\n"
      << from_refits;

  // The camera's share: the principal point's standard errors plus the detector's floor.
  intrinsics.cx_sd_px = 0.3;
  intrinsics.cy_sd_px = 0.4;
  const Eigen::Matrix2d c = server::SharedOffsetCovariance(intrinsics, 0.03);
  EXPECT_NEAR(c(0, 0), 0.09 + 0.0009, 1e-15);
  EXPECT_NEAR(c(1, 1), 0.16 + 0.0009, 1e-15);
  EXPECT_EQ(c(0, 1), 0);
}

TEST(CameraBodyPose, OneTagOfTheBodyStillGivesItsPoseAndAWrongIdIsIgnored) {
  const sim::TagRenderer camera(TestCamera());
  const server::CameraIntrinsics intrinsics = IntrinsicsOf(TestCamera());
  const TagLayout layout = PlateLayout();
  std::mt19937_64 rng(5);
  const Rigid3 truth = TiltedPose(500, 35, 20);
  auto detections = NoisyDetections(camera, layout, truth, 0.1, rng);
  detections.resize(1);
  server::TagDetection stranger = detections[0];
  stranger.id = 400;  // not on this body
  detections.push_back(stranger);
  const auto pose = server::EstimateBodyPose(layout, detections, intrinsics);
  ASSERT_TRUE(pose.has_value());
  EXPECT_EQ(pose->tag_ids, std::vector<int>{10});
  EXPECT_FALSE(pose->ambiguous);
  EXPECT_LT(camera_test::TranslationError(pose->body_to_camera, truth), 3.0);
  EXPECT_LT(camera_test::RotationErrorDeg(pose->body_to_camera, truth), 1.5);
  // A tag reported twice in one frame cannot be trusted: with only that tag there is no pose.
  detections[1] = detections[0];
  EXPECT_FALSE(server::EstimateBodyPose(layout, detections, intrinsics).has_value());
}

TEST(CameraBodyPose, RenderedImagesGivePoseWithinAMillimetreAndAnHonestCovariance) {
  const sim::SimCamera sim_camera = TestCamera();
  sim::TagRenderer renderer(sim_camera);
  const server::CameraIntrinsics intrinsics = IntrinsicsOf(sim_camera);
  const TagLayout layout = PlateLayout();
  server::TagDetector detector;
  std::mt19937_64 rng(77);
  std::uniform_real_distribution<double> tilt(10, 45), azimuth(0, 360), distance(400, 700);

  // Calibrate the corner noise on the first renders (the "calibrated pixel noise"), then check the
  // covariance with it on fresh renders.
  auto render = [&](int seed, const Rigid3& truth) {
    sim::RenderOptions options;
    options.seed = seed;
    return renderer.Render({SimBodyOf(layout, truth)}, options);
  };
  double corner_err2 = 0;
  int corner_count = 0;
  for (int k = 0; k < 12; ++k) {
    const Rigid3 truth = TiltedPose(distance(rng), tilt(rng), azimuth(rng));
    const sim::RenderedFrame frame = render(1000 + k, truth);
    for (const auto& d : detector.Detect(camera_test::View(frame.image)))
      for (const auto& t : frame.tags)
        if (t.id == d.id)
          for (int c = 0; c < 4; ++c) {
            corner_err2 += (d.corners_px[c] - t.corners_px[c]).squaredNorm();
            corner_count += 2;
          }
  }
  ASSERT_GT(corner_count, 12 * 4 * 2 * 3);
  const double sigma_px = std::sqrt(corner_err2 / corner_count);
  server::BodyPoseOptions options;
  options.tag.sigma_px = sigma_px;

  double nees_sum = 0, t_err2 = 0, r_err2 = 0;
  constexpr int kTrials = 30;
  for (int k = 0; k < kTrials; ++k) {
    const Rigid3 truth = TiltedPose(distance(rng), tilt(rng), azimuth(rng));
    const sim::RenderedFrame frame = render(2000 + k, truth);
    const auto pose = server::EstimateBodyPose(
        layout, detector.Detect(camera_test::View(frame.image)), intrinsics, options);
    ASSERT_TRUE(pose.has_value());
    nees_sum += Nees(truth, pose->body_to_camera, pose->covariance);
    t_err2 += (pose->body_to_camera.translation() - truth.translation()).squaredNorm();
    r_err2 += std::pow(camera_test::RotationErrorDeg(pose->body_to_camera, truth), 2);
  }
  const double mean_nees = nees_sum / kTrials;
  std::printf(
      "rendered plate at 400-700 mm: corner sigma %.3f px, translation RMS %.3f mm, "
      "rotation RMS %.3f deg, mean NEES %.2f (6)\n",
      sigma_px, std::sqrt(t_err2 / kTrials), std::sqrt(r_err2 / kTrials), mean_nees);
  EXPECT_LT(std::sqrt(t_err2 / kTrials), 1.0);
  // Rendered corners are not exactly independent Gaussians; a factor of two either way would
  // still be a covariance that misleads, so the band is [3, 12].
  EXPECT_GT(mean_nees, 3.0);
  EXPECT_LT(mean_nees, 12.0);
}

TEST(CameraFusion, ThreeCamerasFusedBeatEachCameraAloneWithAnHonestCovariance) {
  const sim::TagRenderer camera(TestCamera());
  const server::CameraIntrinsics intrinsics = IntrinsicsOf(TestCamera());
  const TagLayout layout = PlateLayout();
  constexpr double kSigmaPx = 0.25;
  server::BodyPoseOptions options;
  options.tag.sigma_px = kSigmaPx;
  options.tag.shared_offset_px = 0;  // this noise model has no error shared by a view's corners
  // Three cameras on an arc 600 mm from the body, looking at it; the rig frame is camera 0's.
  std::vector<Rigid3> camera_to_rig;
  for (double yaw_deg : {0.0, 35.0, -40.0}) {
    const Rigid3 rig_to_camera =
        Rigid3(Eigen::Translation3d(0, 0, 600)) *
        FromRotationVector(Eigen::Vector3d(0, RadiansFromDegrees(yaw_deg), 0)) *
        Rigid3(Eigen::Translation3d(0, 0, -600));
    camera_to_rig.push_back(rig_to_camera.inverse());
  }
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> tilt(0, 20), azimuth(0, 360);
  constexpr int kTrials = 200;
  std::vector<double> single_err2(3, 0.0);
  double fused_err2 = 0, fused_nees = 0;
  for (int trial = 0; trial < kTrials; ++trial) {
    const Rigid3 body_to_rig = TiltedPose(600, tilt(rng), azimuth(rng));
    std::vector<server::PoseEstimate> in_rig;
    for (std::size_t c = 0; c < camera_to_rig.size(); ++c) {
      const Rigid3 body_to_camera = camera_to_rig[c].inverse() * body_to_rig;
      const auto pose = server::EstimateBodyPose(
          layout, NoisyDetections(camera, layout, body_to_camera, kSigmaPx, rng), intrinsics,
          options);
      ASSERT_TRUE(pose.has_value());
      server::PoseEstimate estimate;
      estimate.transform = camera_to_rig[c] * pose->body_to_camera;
      estimate.covariance =
          ComposeCovariance(camera_to_rig[c], PoseCovariance::Zero(), pose->covariance);
      single_err2[c] +=
          (estimate.transform.translation() - body_to_rig.translation()).squaredNorm();
      in_rig.push_back(estimate);
    }
    const server::PoseEstimate fused = server::FusePoseEstimates(in_rig);
    fused_err2 += (fused.transform.translation() - body_to_rig.translation()).squaredNorm();
    fused_nees += Nees(body_to_rig, fused.transform, fused.covariance);
  }
  const double fused_rms = std::sqrt(fused_err2 / kTrials);
  std::printf("translation RMS: cameras %.3f %.3f %.3f mm, fused %.3f mm; fused mean NEES %.2f\n",
              std::sqrt(single_err2[0] / kTrials), std::sqrt(single_err2[1] / kTrials),
              std::sqrt(single_err2[2] / kTrials), fused_rms, fused_nees / kTrials);
  for (double e2 : single_err2) EXPECT_LT(fused_rms, 0.8 * std::sqrt(e2 / kTrials));
  EXPECT_NEAR(fused_nees / kTrials, 6.0, 0.9);  // sd of the mean: sqrt(12 / 200) = 0.24
}

TEST(CameraFusion, OneEstimateIsItselfAndBadInputIsRefused) {
  server::PoseEstimate a;
  a.transform = TiltedPose(500, 10, 0);
  a.covariance = PoseCovariance::Identity() * 0.01;
  const auto fused = server::FusePoseEstimates({a});
  EXPECT_TRUE(fused.transform.isApprox(a.transform));
  EXPECT_THROW(server::FusePoseEstimates({}), std::invalid_argument);
  a.covariance(0, 0) = -1;
  EXPECT_THROW(server::FusePoseEstimates({a, a}), std::invalid_argument);
}

}  // namespace
}  // namespace ostnav
