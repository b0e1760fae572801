// What a frame shows from the transforms at one instant: placement by the frame chain and by B2,
// and the tracking-loss rules (hidden, warning style, banner), without OpenGL.

#include "hmd_client/scene_frame.h"
#include "hmd_client/uncertainty_halo.h"

#include "hmd_client/live_transforms.h"

#include <gtest/gtest.h>

#include <cmath>

namespace ostnav::hmd {
namespace {

constexpr const char* kScene = R"({
  "eyes": { "width": 640, "height": 512,
            "intrinsics": { "fx": 700, "fy": 700, "cx": 319.5, "cy": 255.5 }, "ipd_mm": 64 },
  "transforms": {
    "live": [ { "name": "HMDToTracker", "max_age_s": 0.1 },
              { "name": "ReferenceToTracker", "max_age_s": 0.1 },
              { "name": "StylusTipToReference", "max_age_s": 0.1 } ],
    "static": [ { "name": "ImageToReference",
                  "matrix": [0, -1, 0, 5,  1, 0, 0, -7,  0, 0, 1, 20,  0, 0, 0, 1] } ]
  },
  "models": [ { "name": "skull", "shape": { "type": "sphere", "center": [0, 0, 0], "radius_mm": 40 } } ],
  "plan": { "entry": [0, 0, 60], "target": [0, 0, 0] },
  "instrument": { "tip_frame": "StylusTip" }
})";

SceneMeshIds Ids() {
  SceneMeshIds ids;
  ids.models = {0};
  ids.plan = 1;
  ids.plan_marker = 2;
  ids.instrument = 3;
  ids.tip_marker = 4;
  ids.unit_sphere = 5;
  return ids;
}

TimedPose Pose(const Rigid3& transform, double t, PoseStatus status = PoseStatus::kOk) {
  TimedPose pose;
  pose.transform = transform;
  pose.timestamp_s = t;
  pose.status = status;
  return pose;
}

struct Fixture {
  SceneConfig config = ParseSceneConfig(kScene, "/tmp/scene.json");
  TransformRepository repository;
  Rigid3 hmd_to_tracker =
      FromRotationVector(Eigen::Vector3d(3.0, 0.1, -0.2), Eigen::Vector3d(10, 20, -400));
  Rigid3 reference_to_tracker =
      FromRotationVector(Eigen::Vector3d(0, -1.4, 0.1), Eigen::Vector3d(-40, -60, -900));
  // The stylus tip 30 mm above the target (image z), pointing down at it.
  Rigid3 tip_to_image =
      FromRotationVector(Eigen::Vector3d(3.14159265358979, 0, 0), Eigen::Vector3d(0, 0, 30));

  Fixture() { PrepareRepository(config, repository); }

  Rigid3 ImageToReference() const { return config.statics[0].transform; }
  void Feed(double t, PoseStatus stylus_status = PoseStatus::kOk) {
    repository.UpdateLive("HMDToTracker", Pose(hmd_to_tracker, t));
    repository.UpdateLive("ReferenceToTracker", Pose(reference_to_tracker, t));
    repository.UpdateLive("StylusTipToReference",
                          Pose(ImageToReference() * tip_to_image, t, stylus_status));
  }
  Rigid3 ExpectedImageToHmd() const {
    return hmd_to_tracker.inverse() * reference_to_tracker * ImageToReference();
  }
};

const DrawItem* FindMesh(const DrawList& list, int mesh) {
  for (const DrawItem& item : list.items) {
    if (item.mesh == mesh) return &item;
  }
  return nullptr;
}

TEST(SceneFrameTest, AllTrackedDrawsEverythingPlacedByTheFrameChainAndGivesTheNumbers) {
  Fixture f;
  f.Feed(1.0);
  SceneFrameBuilder builder(f.config, Ids());
  const SceneFrame frame = builder.Build(f.repository, 1.01);
  EXPECT_EQ(frame.scene, Visibility::kNormal);
  EXPECT_EQ(frame.instrument, Visibility::kNormal);
  EXPECT_TRUE(frame.list.banner.empty());
  const DrawItem* skull = FindMesh(frame.list, 0);
  ASSERT_NE(skull, nullptr);
  EXPECT_TRUE(skull->object_to_hmd.isApprox(f.ExpectedImageToHmd(), 1e-12));
  const DrawItem* tip = FindMesh(frame.list, 3);
  ASSERT_NE(tip, nullptr);
  EXPECT_TRUE(tip->object_to_hmd.isApprox(f.ExpectedImageToHmd() * f.tip_to_image, 1e-9));
  ASSERT_TRUE(frame.numbers);
  EXPECT_NEAR(frame.numbers->tip_to_target_mm, 30.0, 1e-9);
  EXPECT_NEAR(frame.numbers->angle_to_trajectory_deg, 0.0, 1e-6);
  EXPECT_NEAR(frame.numbers->tip_to_trajectory_line_mm, 0.0, 1e-9);
  ASSERT_TRUE(frame.oldest_pose_time_s);
  EXPECT_DOUBLE_EQ(*frame.oldest_pose_time_s, 1.0);
}

TEST(SceneFrameTest, B2PlacementEqualsTheFrameChainAfterTheHeadAndThePatientMove) {
  Fixture chain;
  Fixture b2;
  b2.config.placement = Placement::kB2;
  b2.config.vcs_to_hmd =
      FromRotationVector(Eigen::Vector3d(0.1, 0.2, 0.3), Eigen::Vector3d(1, 2, 3));
  SceneFrameBuilder chain_builder(chain.config, Ids());
  SceneFrameBuilder b2_builder(b2.config, Ids());
  b2.Feed(1.0);
  ASSERT_TRUE(b2_builder.ImageToHmd(b2.repository, 1.0).ok());  // anchors B1, A1, A3
  // Head and patient move (S1's A2 and A4).
  for (Fixture* f : {&chain, &b2}) {
    f->hmd_to_tracker =
        FromRotationVector(Eigen::Vector3d(2.9, 0.3, -0.1), Eigen::Vector3d(30, 5, -420));
    f->reference_to_tracker =
        FromRotationVector(Eigen::Vector3d(0.1, -1.3, 0.2), Eigen::Vector3d(-20, -70, -880));
    f->Feed(2.0);
  }
  const TransformResult by_chain = chain_builder.ImageToHmd(chain.repository, 2.0);
  const TransformResult by_b2 = b2_builder.ImageToHmd(b2.repository, 2.0);
  ASSERT_TRUE(by_chain.ok());
  ASSERT_TRUE(by_b2.ok());
  EXPECT_TRUE(by_b2.pose.transform.isApprox(by_chain.pose.transform, 1e-9));
}

TEST(SceneFrameTest, StaleHmdHidesTheWholeSceneAndTheBannerSaysWhy) {
  Fixture f;
  f.Feed(1.0);
  f.repository.UpdateLive("ReferenceToTracker", Pose(f.reference_to_tracker, 1.2));
  f.repository.UpdateLive("StylusTipToReference", Pose(f.ImageToReference() * f.tip_to_image, 1.2));
  SceneFrameBuilder builder(f.config, Ids());
  const SceneFrame frame = builder.Build(f.repository, 1.25);  // HMD pose 0.25 s old, window 0.1
  EXPECT_EQ(frame.scene, Visibility::kHidden);
  EXPECT_EQ(frame.instrument, Visibility::kHidden);
  EXPECT_TRUE(frame.list.items.empty());
  ASSERT_GE(frame.list.banner.size(), 2u);
  EXPECT_NE(frame.list.banner[0].find("TRACKING LOST"), std::string::npos);
  EXPECT_NE(frame.list.banner[1].find("HMDToTracker"), std::string::npos) << frame.list.banner[1];
  // The stylus is still tracked against the patient: the numbers stay.
  EXPECT_TRUE(frame.numbers);
}

TEST(SceneFrameTest, MissingStylusHidesOnlyTheInstrumentAndItsNumbers) {
  Fixture f;
  f.Feed(1.0, PoseStatus::kMissing);
  SceneFrameBuilder builder(f.config, Ids());
  const SceneFrame frame = builder.Build(f.repository, 1.0);
  EXPECT_EQ(frame.scene, Visibility::kNormal);
  EXPECT_EQ(frame.instrument, Visibility::kHidden);
  EXPECT_NE(FindMesh(frame.list, 0), nullptr);
  EXPECT_EQ(FindMesh(frame.list, 3), nullptr);
  EXPECT_EQ(FindMesh(frame.list, 4), nullptr);
  EXPECT_FALSE(frame.numbers);
  ASSERT_FALSE(frame.list.banner.empty());
  EXPECT_NE(frame.list.banner[0].find("Stylus hidden"), std::string::npos) << frame.list.banner[0];
  ASSERT_FALSE(frame.list.numbers.empty());
  EXPECT_NE(frame.list.numbers[0].find("not tracked"), std::string::npos);
}

TEST(SceneFrameTest, PartiallyOutOfVolumeStylusIsDrawnInTheWarningStyle) {
  Fixture f;
  f.Feed(1.0, PoseStatus::kPartiallyOutOfVolume);
  SceneFrameBuilder builder(f.config, Ids());
  const SceneFrame frame = builder.Build(f.repository, 1.0);
  EXPECT_EQ(frame.instrument, Visibility::kWarning);
  const DrawItem* shaft = FindMesh(frame.list, 3);
  ASSERT_NE(shaft, nullptr);
  EXPECT_EQ(shaft->style, DrawStyle::kWarning);
  EXPECT_EQ(FindMesh(frame.list, 0)->style, DrawStyle::kShaded);
  ASSERT_FALSE(frame.list.banner.empty());
  EXPECT_NE(frame.list.banner[0].find("REDUCED ACCURACY"), std::string::npos);
  ASSERT_TRUE(frame.numbers);
  EXPECT_NE(frame.list.numbers[0].find("reduced accuracy"), std::string::npos);
}

TEST(SceneFrameTest, UncertaintyHalosAtTheTargetAndTheTipHaveThe95PercentRadius) {
  Fixture f;
  f.config.uncertainty.registration_tre_rms_mm = 1.0;
  f.Feed(1.0);
  // The stylus pose now comes with a covariance: 0.25 mm per axis in translation.
  TimedPose stylus = Pose(f.ImageToReference() * f.tip_to_image, 1.01);
  PoseCovariance covariance = PoseCovariance::Zero();
  covariance.bottomRightCorner<3, 3>() = Eigen::Matrix3d::Identity() * 0.0625;
  stylus.covariance = covariance;
  f.repository.UpdateLive("StylusTipToReference", stylus);
  SceneFrameBuilder builder(f.config, Ids());
  const SceneFrame frame = builder.Build(f.repository, 1.01);
  // Isotropic: r95 = sqrt(chi2_3(0.95) * sigma^2), sigma^2 = TRE^2 / 3 (+ 0.0625 at the tip).
  ASSERT_TRUE(frame.target_halo_mm && frame.tip_halo_mm);
  EXPECT_NEAR(*frame.target_halo_mm, std::sqrt(7.814727903251178 / 3.0), 1e-3);
  EXPECT_NEAR(*frame.tip_halo_mm, std::sqrt(7.814727903251178 * (1.0 / 3.0 + 0.0625)), 1e-3);
  ASSERT_FALSE(frame.list.numbers.empty());
  EXPECT_NE(frame.list.numbers.back().find("95% bound: target 1.6 mm, tip 1.8 mm"),
            std::string::npos)
      << frame.list.numbers.back();
  EXPECT_EQ(frame.list.numbers.back().find("unknown"), std::string::npos);
  // Both halos go to the renderer with their covariance in the HMD frame (drawn as circles).
  ASSERT_EQ(frame.list.halos.size(), 2u);
  EXPECT_NEAR(RadiusContaining(frame.list.halos[0].covariance_in_hmd), *frame.target_halo_mm, 1e-6);
  EXPECT_NEAR(RadiusContaining(frame.list.halos[1].covariance_in_hmd), *frame.tip_halo_mm, 1e-6);
  EXPECT_EQ(frame.list.halos[0].label, "1.6 mm");
}

TEST(SceneFrameTest, HaloWithoutTrackingCovarianceSaysSo) {
  Fixture f;
  f.config.uncertainty.registration_tre_rms_mm = 1.0;
  f.Feed(1.0);
  SceneFrameBuilder builder(f.config, Ids());
  const SceneFrame frame = builder.Build(f.repository, 1.0);
  EXPECT_NE(frame.list.numbers.back().find("tracking covariance unknown"), std::string::npos)
      << frame.list.numbers.back();
}

TEST(SceneFrameTest, NavigationNumbersForATiltedInstrumentBesideThePlan) {
  // Tip 3 mm beside the trajectory (x), 40 mm above the target, tilted 10 degrees about y.
  const double tilt = RadiansFromDegrees(10.0);
  const Rigid3 tip_to_image =
      FromRotationVector(Eigen::Vector3d(0, 3.14159265358979 + tilt, 0), Eigen::Vector3d(3, 0, 40));
  const NavigationNumbers n =
      ComputeNavigationNumbers(tip_to_image, Eigen::Vector3d(0, 0, 60), Eigen::Vector3d(0, 0, 0));
  EXPECT_NEAR(n.tip_to_target_mm, std::sqrt(9.0 + 1600.0), 1e-9);
  EXPECT_NEAR(n.angle_to_trajectory_deg, 10.0, 1e-6);
  EXPECT_NEAR(n.tip_to_trajectory_line_mm, 3.0, 1e-9);
}

}  // namespace
}  // namespace ostnav::hmd
