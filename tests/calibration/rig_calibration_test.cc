// Rig calibration on simulated observations: a body with four 40 mm tags moves in front of two
// (or three) HD cameras with lens distortion; its corners are projected exactly, given 0.3 px of
// Gaussian noise, and 3 % of them a gross error of 6-10 px. The bundle adjustment must recover
// the true CameraBToCameraA within 0.5 mm and 0.1 degrees and beat pairwise PnP averaging.
#include "calibration/rig_calibration.h"
#include "core/refused_input.h"

#include <gtest/gtest.h>

#include <iostream>
#include <random>

namespace ostnav::calibration {
namespace {

PinholeCamera HdCamera(double fx, double cx, double cy) {
  return {1920, 1080, fx, fx * 1.001, cx, cy, {-0.02, 0.01, 0, 0, 0}};
}

// Four tags on a body: two side by side, two tilted by 30 degrees away from the middle.
TagLayout Body() {
  TagLayout layout;
  layout.body = "Reference";
  const auto place = [](int id, double x, double y, double tilt_deg) {
    TagPlacement tag;
    tag.id = id;
    tag.size_mm = 40;
    tag.tag_to_body = FromRotationVector(Eigen::Vector3d(0, RadiansFromDegrees(tilt_deg), 0),
                                         Eigen::Vector3d(x, y, 0));
    return tag;
  };
  layout.tags = {place(0, -30, -25, 0), place(1, 30, -25, 0), place(2, -65, 30, -30),
                 place(3, 65, 30, 30)};
  return layout;
}

struct Scene {
  std::vector<PinholeCamera> cameras;
  std::vector<Rigid3> camera_to_a;  // the truth; [0] is identity
  std::vector<RigTagObservation> observations;
};

// `frames` body poses about 750 mm in front of camera A.
Scene MakeScene(int camera_count, int frames, unsigned seed, double outlier_fraction) {
  Scene scene;
  scene.cameras = {HdCamera(1400, 962.3, 537.1), HdCamera(1385, 955.0, 545.4),
                   HdCamera(1410, 958.8, 539.9)};
  scene.cameras.resize(camera_count);
  scene.camera_to_a = {
      Rigid3::Identity(),
      FromRotationVector(Eigen::Vector3d(0.02, RadiansFromDegrees(-14), 0.01),
                         Eigen::Vector3d(310, 12, 35)),
      FromRotationVector(Eigen::Vector3d(RadiansFromDegrees(10), RadiansFromDegrees(12), 0),
                         Eigen::Vector3d(-280, -150, 60))};
  scene.camera_to_a.resize(camera_count);
  const TagLayout layout = Body();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(-1, 1);
  std::normal_distribution<double> noise(0, 0.3);
  std::uniform_real_distribution<double> chance(0, 1);
  for (int f = 0; f < frames; ++f) {
    const Rigid3 body_to_a = FromRotationVector(
        Eigen::Vector3d(RadiansFromDegrees(25 * unit(rng)), RadiansFromDegrees(25 * unit(rng)),
                        RadiansFromDegrees(40 * unit(rng))),
        Eigen::Vector3d(150 + 120 * unit(rng), 80 * unit(rng), 750 + 120 * unit(rng)));
    for (int c = 0; c < camera_count; ++c) {
      const Rigid3 body_to_camera = scene.camera_to_a[c].inverse() * body_to_a;
      for (const TagPlacement& tag : layout.tags) {
        RigTagObservation o;
        o.camera = c;
        o.frame = f;
        o.tag_id = tag.id;
        bool inside = true;
        const std::vector<Eigen::Vector3d> corners = layout.CornersInBody(tag);
        for (int k = 0; k < 4; ++k) {
          const Eigen::Vector2d p = scene.cameras[c].Project(body_to_camera * corners[k]);
          inside = inside && p.x() > 0 && p.y() > 0 && p.x() < 1919 && p.y() < 1079;
          o.corners_px[k] = p + Eigen::Vector2d(noise(rng), noise(rng));
          if (chance(rng) < outlier_fraction) {
            const double angle = 3.14159 * unit(rng);
            o.corners_px[k] +=
                (8 + 2 * unit(rng)) * Eigen::Vector2d(std::cos(angle), std::sin(angle));
          }
        }
        if (inside) scene.observations.push_back(o);
      }
    }
  }
  return scene;
}

struct Error {
  double mm = 0, deg = 0;
};
Error Compare(const Rigid3& estimate, const Rigid3& truth) {
  return {(estimate.translation() - truth.translation()).norm(),
          DegreesFromRadians(RotationAngleBetween(estimate.linear(), truth.linear()))};
}

TEST(RigCalibration, BundleAdjustmentRecoversCameraBToCameraAAndBeatsPnpAveraging) {
  const Scene scene = MakeScene(2, 30, 7, 0.03);
  const RigCalibrationResult rig = CalibrateRig(scene.cameras, Body(), scene.observations);
  ASSERT_EQ(rig.cameras.size(), 2u);
  const Error adjusted = Compare(rig.cameras[1].camera_to_rig, scene.camera_to_a[1]);
  const Error averaged = Compare(rig.cameras[1].initial_camera_to_rig, scene.camera_to_a[1]);
  std::cout << "CameraBToCameraA error: bundle adjustment " << adjusted.mm << " mm " << adjusted.deg
            << " deg; pairwise PnP averaging " << averaged.mm << " mm " << averaged.deg
            << " deg; rms " << rig.rms_px << " px, outliers " << rig.cameras[0].outliers << " + "
            << rig.cameras[1].outliers << " of " << rig.cameras[0].corners + rig.cameras[1].corners
            << "\n";
  EXPECT_TRUE(rig.converged) << rig.solver_report;
  EXPECT_LT(adjusted.mm, 0.5);
  EXPECT_LT(adjusted.deg, 0.1);
  EXPECT_LT(adjusted.mm, averaged.mm);
  EXPECT_LT(adjusted.deg, averaged.deg);
  EXPECT_TRUE(rig.cameras[0].camera_to_rig.isApprox(Rigid3::Identity()));
  // 0.3 px noise per coordinate: about 0.42 px per corner.
  EXPECT_NEAR(rig.cameras[1].rms_px, 0.42, 0.08);
  // Most of the 3 % gross corner errors are found (a few fall under 3 px after noise).
  EXPECT_GT(rig.cameras[1].outliers, 0);
  EXPECT_LT(rig.cameras[1].outliers, rig.cameras[1].corners / 20);
}

TEST(RigCalibration, ThreeCamerasWithoutOutliers) {
  const Scene scene = MakeScene(3, 25, 8, 0.0);
  const RigCalibrationResult rig = CalibrateRig(scene.cameras, Body(), scene.observations);
  for (int c = 1; c < 3; ++c) {
    const Error e = Compare(rig.cameras[c].camera_to_rig, scene.camera_to_a[c]);
    std::cout << "camera " << c << ": " << e.mm << " mm " << e.deg << " deg\n";
    EXPECT_LT(e.mm, 0.5) << c;
    EXPECT_LT(e.deg, 0.1) << c;
    EXPECT_EQ(rig.cameras[c].outliers, 0);
  }
  EXPECT_EQ(rig.body_to_rig.size(), 25u);
}

TEST(RigCalibration, RefusesACameraThatSharesNoFrames) {
  Scene scene = MakeScene(2, 12, 9, 0.0);
  // Camera B sees only frames camera A does not.
  std::vector<RigTagObservation> kept;
  for (const RigTagObservation& o : scene.observations)
    if ((o.camera == 0) == (o.frame < 6)) kept.push_back(o);
  try {
    CalibrateRig(scene.cameras, Body(), kept);
    FAIL() << "accepted";
  } catch (const RefusedInput& e) {
    EXPECT_NE(std::string(e.what()).find("camera 1 shares fewer than"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(CalibrateRig({scene.cameras[0]}, Body(), scene.observations), RefusedInput);
}

}  // namespace
}  // namespace ostnav::calibration
