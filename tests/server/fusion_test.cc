// The fusion point (server/fusion.h) on samples of known noise: an NDI tracker's
// ReferenceToTracker with the marker-fit covariance of the real 8700339 reference, and a camera's
// ReferenceTagsToCamA with a camera-like covariance (weak along its viewing axis), both drawn
// from their covariances around the ground truth (seeded). The in-test samples stand for the
// devices' output; the statics go through a real TransformRepository.
#include "server/fusion.h"

#include "core/pose_covariance.h"
#include "core/rigid_transform.h"
#include "core/transform_repository.h"
#include "ndi/marker_fit_covariance.h"
#include "ndi/rom_file.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <string>
#include <vector>

namespace ostnav::server {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kNdiPeriodS = 0.05;         // Vicra, 20 Hz
constexpr double kCameraPeriodS = 1.0 / 30;  // 30 fps
constexpr double kNdiWindowS = 0.15;
constexpr double kCameraWindowS = 0.1;

Rigid3 Pose(const Eigen::Vector3d& rotation_deg, const Eigen::Vector3d& translation_mm) {
  return FromRotationVector(rotation_deg * kPi / 180, translation_mm);
}

PoseTangent Gaussian(const PoseCovariance& covariance, std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0, 1);
  PoseTangent z;
  for (int i = 0; i < 6; ++i) z(i) = normal(rng);
  const Eigen::LLT<PoseCovariance> llt(covariance);
  return llt.matrixL() * z;
}

// The virtual scene: a reference moving at `velocity_mm_s` (or still) in front of the tracker,
// a camera 45 degrees to the side, and the tag plate on the reference.
struct Scene {
  Rigid3 reference_start = Pose({0, -90, 0}, {-40, -30, -900});
  Eigen::Vector3d velocity_mm_s = Eigen::Vector3d::Zero();
  Rigid3 cam_a_to_tracker = Pose({0, 45, 0}, {-700, 0, -250});
  Rigid3 tags_to_reference = Pose({0, 90, 0}, {0, 0, 25});
  // What the calibration files say CamAToTracker is (a hand-eye error, if any).
  Rigid3 cam_a_to_tracker_calibrated = cam_a_to_tracker;
  PoseCovariance camera_covariance_in_camera;  // left perturbation in the camera frame
  ndi::MarkerFitCovariance ndi_fit;

  Scene()
      : ndi_fit(ndi::LoadRomFile(std::string(OSTNAV_SHARED_DIR) +
                                 "/data/plus/NdiToolDefinitions/8700339.rom")
                    .geometry.markers_mm,
                0.25) {
    // A 40 mm tag body at about 0.7 m: sub-millimetre across the image, poor along the depth,
    // the rotation about the viewing axis well determined and the tilts less so.
    const double mrad = 1e-3;
    Eigen::Matrix<double, 6, 1> sigma;
    sigma << 2.0 * mrad, 2.0 * mrad, 0.5 * mrad, 0.12, 0.12, 0.9;
    camera_covariance_in_camera = CameraCovariance(sigma, TagsToCamA(0).translation());
  }

  // A camera's covariance: `sigma` is [rotation about the body's centre; translation], both on
  // the camera's axes; as a left perturbation in the camera frame the rotation acts about the
  // camera's origin, so it is moved there: Sigma = Ad_P Sigma_centre Ad_P^T, P = Translate(p).
  static PoseCovariance CameraCovariance(const Eigen::Matrix<double, 6, 1>& sigma,
                                         const Eigen::Vector3d& body_in_camera_mm) {
    Rigid3 to_centre = Rigid3::Identity();
    to_centre.translation() = body_in_camera_mm;
    const PoseAdjoint ad = Adjoint(to_centre);
    const PoseCovariance at_centre = sigma.cwiseAbs2().asDiagonal();
    return ad * at_centre * ad.transpose();
  }

  Rigid3 ReferenceToTracker(double t) const {
    Rigid3 pose = reference_start;
    pose.translation() += t * velocity_mm_s;
    return pose;
  }
  Rigid3 TagsToCamA(double t) const {
    return cam_a_to_tracker.inverse() * ReferenceToTracker(t) * tags_to_reference;
  }
  PoseCovariance NdiCovariance(double t) const { return ndi_fit.InTracker(ReferenceToTracker(t)); }
  // The camera's covariance brought to ReferenceToTracker (as the fusion computes it).
  PoseCovariance CameraCovarianceInTracker() const {
    const PoseAdjoint ad = Adjoint(cam_a_to_tracker_calibrated);
    return ad * camera_covariance_in_camera * ad.transpose();
  }
};

FusionConfig TwoSourceConfig(double handover_s) {
  FusionConfig config;
  config.output = TransformName("Reference", "Tracker");
  config.sources = {{"Polaris", TransformName("Reference", "Tracker")},
                    {"CamA", TransformName("ReferenceTags", "CamA")}};
  config.handover_s = handover_s;
  return config;
}

// A repository with the scene's calibrations and the output declared, and the fusion point.
struct Rig {
  TransformRepository repository;
  Fusion fusion;

  Rig(const Scene& scene, double handover_s) : fusion({TwoSourceConfig(handover_s)}) {
    repository.SetStatic("CamAToTracker", scene.cam_a_to_tracker_calibrated);
    repository.SetStatic("ReferenceTagsToReference", scene.tags_to_reference);
    fusion.AddSource("Polaris", {{"ReferenceToTracker", kNdiWindowS}});
    fusion.AddSource("CamA", {{"ReferenceTagsToCamA", kCameraWindowS}});
    for (const LiveTransformSpec& spec : fusion.Outputs()) {
      repository.DeclareLive(spec.name, spec.validity_window_s);
    }
    fusion.Check(repository);
  }
};

// One device sample of the scene at time t: OK with noise drawn from its covariance, or the
// status given (no pose).
struct Event {
  double time_s;
  bool ndi;  // else the camera
};

struct Output {
  LiveSample sample;
  Event event;
};

// Runs both sources from `start_s` to `end_s`; `status_of(event)` says what each reports.
std::vector<Output> RunSources(Rig& rig, const Scene& scene, double start_s, double end_s,
                               std::mt19937_64& rng,
                               const std::function<PoseStatus(const Event&)>& status_of,
                               std::vector<LiveSample>* ndi_samples = nullptr,
                               std::vector<LiveSample>* camera_samples = nullptr) {
  std::vector<Event> events;
  for (double t = std::ceil(start_s / kNdiPeriodS) * kNdiPeriodS + 0.003; t < end_s;
       t += kNdiPeriodS)
    events.push_back({t, true});
  for (double t = std::ceil(start_s / kCameraPeriodS) * kCameraPeriodS; t < end_s;
       t += kCameraPeriodS)
    events.push_back({t, false});
  std::sort(events.begin(), events.end(),
            [](const Event& a, const Event& b) { return a.time_s < b.time_s; });
  std::vector<Output> outputs;
  for (const Event& event : events) {
    LiveSample sample;
    sample.pose.timestamp_s = event.time_s;
    sample.pose.status = status_of(event);
    if (event.ndi) {
      sample.transform_name = "ReferenceToTracker";
      if (sample.pose.ok()) {
        const PoseCovariance covariance = scene.NdiCovariance(event.time_s);
        sample.pose.transform =
            Se3Exp(Gaussian(covariance, rng)) * scene.ReferenceToTracker(event.time_s);
        sample.pose.covariance = covariance;
      }
      if (ndi_samples) ndi_samples->push_back(sample);
    } else {
      sample.transform_name = "ReferenceTagsToCamA";
      if (sample.pose.ok()) {
        sample.pose.transform = Se3Exp(Gaussian(scene.camera_covariance_in_camera, rng)) *
                                scene.TagsToCamA(event.time_s);
        sample.pose.covariance = scene.camera_covariance_in_camera;
      }
      if (camera_samples) camera_samples->push_back(sample);
    }
    const std::optional<LiveSample> out =
        rig.fusion.Fuse(event.ndi ? "Polaris" : "CamA", sample, rig.repository);
    EXPECT_TRUE(out.has_value());
    if (!out) continue;
    EXPECT_EQ(out->transform_name, "ReferenceToTracker");
    outputs.push_back({*out, event});
  }
  return outputs;
}

PoseStatus AllOk(const Event&) {
  return PoseStatus::kOk;
}

// The camera's ReferenceTagsToCamA as the ReferenceToTracker it says (with the calibration).
Rigid3 CameraAsReferenceToTracker(const Scene& scene, const Rigid3& tags_to_cam_a) {
  return scene.cam_a_to_tracker_calibrated * tags_to_cam_a * scene.tags_to_reference.inverse();
}

double PositionError(const Rigid3& estimate, const Rigid3& truth) {
  return (estimate.translation() - truth.translation()).norm();
}

double RotationErrorRad(const Rigid3& estimate, const Rigid3& truth) {
  return Eigen::AngleAxisd(estimate.rotation() * truth.rotation().transpose()).angle();
}

double Rms(const std::vector<double>& values) {
  double sum = 0;
  for (double v : values) sum += v * v;
  return std::sqrt(sum / static_cast<double>(values.size()));
}

TEST(Fusion, FusedPoseBeatsEachSourceAloneAndItsCovarianceIsHonest) {
  const Scene scene;
  Rig rig(scene, 1.0);
  std::mt19937_64 rng(20261213);
  std::vector<LiveSample> ndi, camera;
  const std::vector<Output> outputs = RunSources(rig, scene, 0, 30, rng, AllOk, &ndi, &camera);
  const Rigid3 truth = scene.ReferenceToTracker(0);

  std::vector<double> fused_mm, ndi_mm, camera_mm, fused_rad, ndi_rad, camera_rad;
  double nees_sum = 0;
  std::size_t nees_count = 0;
  for (const Output& output : outputs) {
    const TimedPose& pose = output.sample.pose;
    ASSERT_TRUE(pose.ok());
    ASSERT_TRUE(pose.covariance.has_value());
    if (output.event.time_s < 0.5) continue;  // both sources in
    fused_mm.push_back(PositionError(pose.transform, truth));
    fused_rad.push_back(RotationErrorRad(pose.transform, truth));
    const PoseTangent error = Se3Log(truth * pose.transform.inverse());
    nees_sum += error.dot(pose.covariance->ldlt().solve(error));
    ++nees_count;
  }
  for (const LiveSample& s : ndi) {
    ndi_mm.push_back(PositionError(s.pose.transform, truth));
    ndi_rad.push_back(RotationErrorRad(s.pose.transform, truth));
  }
  for (const LiveSample& s : camera) {
    const Rigid3 as_tracker = CameraAsReferenceToTracker(scene, s.pose.transform);
    camera_mm.push_back(PositionError(as_tracker, truth));
    camera_rad.push_back(RotationErrorRad(as_tracker, truth));
  }
  const double nees = nees_sum / static_cast<double>(nees_count);
  RecordProperty("fused_rms_mm", std::to_string(Rms(fused_mm)));
  std::printf(
      "RMS position error: fused %.3f mm, NDI alone %.3f mm, camera alone %.3f mm; rotation "
      "%.3f / %.3f / %.3f mrad; NEES %.2f (expected 6) over %zu outputs\n",
      Rms(fused_mm), Rms(ndi_mm), Rms(camera_mm), 1e3 * Rms(fused_rad), 1e3 * Rms(ndi_rad),
      1e3 * Rms(camera_rad), nees, nees_count);
  // Fused beats each source alone, in position and in rotation.
  EXPECT_LT(Rms(fused_mm), 0.9 * Rms(ndi_mm));
  EXPECT_LT(Rms(fused_mm), 0.9 * Rms(camera_mm));
  EXPECT_LT(Rms(fused_rad), 0.9 * Rms(ndi_rad));
  EXPECT_LT(Rms(fused_rad), 0.9 * Rms(camera_rad));
  // The normalised estimation error squared of a 6-dof pose has expectation 6 when the
  // covariance is honest. The outputs share samples (correlated), so the bound is loose.
  EXPECT_GT(nees, 5.0);
  EXPECT_LT(nees, 7.0);
}

TEST(Fusion, OccludingOneSourceKeepsTheToolTrackedWithThatSourcesStatusAndCovariance) {
  const Scene scene;
  const double handover_s = 0.2;
  Rig rig(scene, handover_s);
  std::mt19937_64 rng(7);
  // 0-2 s both; 2-4 s the camera loses the tags; 4-6 s both; 6-8 s the NDI loses the tool;
  // 8-9 s the tool is out of the NDI's volume and unseen by the camera; 9-10 s neither.
  auto status_of = [](const Event& e) {
    const double t = e.time_s;
    if (e.ndi) {
      if (t >= 6 && t < 8) return PoseStatus::kMissing;
      if (t >= 8 && t < 9) return PoseStatus::kOutOfVolume;
      if (t >= 9) return PoseStatus::kMissing;
      return PoseStatus::kOk;
    }
    return (t >= 2 && t < 4) || t >= 8 ? PoseStatus::kMissing : PoseStatus::kOk;
  };
  std::vector<LiveSample> ndi, camera;
  const std::vector<Output> outputs = RunSources(rig, scene, 0, 10, rng, status_of, &ndi, &camera);
  const Rigid3 truth = scene.ReferenceToTracker(0);
  const PoseCovariance ndi_covariance = scene.NdiCovariance(0);
  const PoseCovariance camera_covariance = scene.CameraCovarianceInTracker();

  std::size_t ndi_only = 0, camera_only = 0, eased_exactly = 0;
  double last_t = -1;
  for (const Output& output : outputs) {
    const TimedPose& pose = output.sample.pose;
    const double t = output.event.time_s;
    EXPECT_GT(pose.timestamp_s, last_t);
    last_t = pose.timestamp_s;
    // Away from the switches (one window after), each phase says what it should.
    const auto in = [&](double from, double to) { return t >= from + 0.15 && t < to; };
    if (in(0, 2) || in(4, 6)) {
      EXPECT_TRUE(pose.ok()) << t;
      EXPECT_LT(pose.covariance->trace(), ndi_covariance.trace()) << t;
    }
    if (in(2, 4)) {
      ASSERT_TRUE(pose.ok()) << t;
      ASSERT_TRUE(pose.covariance.has_value());
      // The NDI's covariance, plus the handover correction's while it lasts.
      EXPECT_GE(pose.covariance->trace(), ndi_covariance.trace() * (1 - 1e-9)) << t;
      EXPECT_LT(PositionError(pose.transform, truth), 1.0) << t;
      ++ndi_only;
      // Eight handover time constants after the loss: exactly the NDI's own pose and covariance.
      if (t > 2 + 8 * handover_s && output.event.ndi) {
        EXPECT_LT((*pose.covariance - ndi_covariance).norm(), 1e-6 * ndi_covariance.norm()) << t;
        const Rigid3 own =
            ndi[static_cast<std::size_t>(
                    std::find_if(ndi.begin(), ndi.end(),
                                 [&](const LiveSample& s) { return s.pose.timestamp_s == t; }) -
                    ndi.begin())]
                .pose.transform;
        EXPECT_LT(PositionError(pose.transform, own), 1e-9) << t;
        ++eased_exactly;
      }
    }
    if (in(6, 8)) {
      ASSERT_TRUE(pose.ok()) << t;
      ASSERT_TRUE(pose.covariance.has_value());
      EXPECT_GE(pose.covariance->trace(), camera_covariance.trace() * (1 - 1e-9)) << t;
      if (t > 6 + 8 * handover_s) {
        EXPECT_LT((*pose.covariance - camera_covariance).norm(), 1e-6 * camera_covariance.norm())
            << t;
      }
      EXPECT_LT(PositionError(pose.transform, truth), 3.0) << t;
      ++camera_only;
    }
    if (in(8, 9)) {
      EXPECT_EQ(pose.status, PoseStatus::kOutOfVolume) << t;
      EXPECT_FALSE(pose.covariance.has_value());
    }
    if (in(9, 10)) {
      EXPECT_EQ(pose.status, PoseStatus::kMissing) << t;
    }
  }
  EXPECT_GT(ndi_only, 60u);
  EXPECT_GT(camera_only, 80u);
  EXPECT_GE(eased_exactly, 6u);  // 3.6 s to 4 s at 20 Hz
}

// The largest change of the output's error (estimate minus truth at its time) from one output
// to the next around each switch of sources, against the combined 3-sigma of the two systems
// along that change: NDI and camera position covariances of the reference origin, summed.
struct HandoverJumps {
  std::vector<double> jump_mm;
  std::vector<double> bound_mm;
};

HandoverJumps MeasureHandovers(double handover_s, const Eigen::Vector3d& velocity_mm_s) {
  Scene scene;
  scene.velocity_mm_s = velocity_mm_s;
  // A hand-eye calibration 0.5 mm and 0.1 degree off: the two systems disagree a little, as
  // they do in practice; that disagreement is what a plain switch shows as a step.
  scene.cam_a_to_tracker_calibrated = Pose({0.1, 0, 0}, {0.3, -0.4, 0.0}) * scene.cam_a_to_tracker;
  HandoverJumps jumps;
  for (int trial = 0; trial < 30; ++trial) {
    Rig rig(scene, handover_s);
    std::mt19937_64 rng(1000 + trial);
    // Both for 1.5 s, the camera lost for 1.5 s, both again for 1.5 s: a loss and a return.
    auto status_of = [](const Event& e) {
      return !e.ndi && e.time_s >= 1.5 && e.time_s < 3.0 ? PoseStatus::kMissing : PoseStatus::kOk;
    };
    const std::vector<Output> outputs = RunSources(rig, scene, 0, 4.5, rng, status_of);
    for (std::size_t i = 1; i < outputs.size(); ++i) {
      const double t = outputs[i].event.time_s;
      const bool at_switch = (t >= 1.5 && t < 1.5 + kCameraWindowS + 0.05) ||
                             (t >= 3.0 && t < 3.0 + kCameraPeriodS + 0.01);
      if (!at_switch) continue;
      const TimedPose& before = outputs[i - 1].sample.pose;
      const TimedPose& after = outputs[i].sample.pose;
      EXPECT_TRUE(before.ok() && after.ok()) << t;
      if (!before.ok() || !after.ok()) continue;
      const Eigen::Vector3d error_before =
          before.transform.translation() -
          scene.ReferenceToTracker(before.timestamp_s).translation();
      const Eigen::Vector3d error_after =
          after.transform.translation() - scene.ReferenceToTracker(after.timestamp_s).translation();
      const Eigen::Vector3d jump = error_after - error_before;
      const Rigid3 truth = scene.ReferenceToTracker(after.timestamp_s);
      const Eigen::Matrix3d combined =
          TransformedPointCovariance(truth, scene.NdiCovariance(after.timestamp_s),
                                     Eigen::Vector3d::Zero()) +
          TransformedPointCovariance(truth, scene.CameraCovarianceInTracker(),
                                     Eigen::Vector3d::Zero());
      const Eigen::Vector3d direction =
          jump.norm() > 0 ? jump.normalized() : Eigen::Vector3d::UnitX();
      jumps.jump_mm.push_back(jump.norm());
      jumps.bound_mm.push_back(3.0 * std::sqrt(direction.dot(combined * direction)));
    }
  }
  return jumps;
}

TEST(Fusion, TheHandoverJumpStaysWithinTheCombinedThreeSigma) {
  for (const Eigen::Vector3d& velocity : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(30, -20, 10)}) {
    const HandoverJumps eased = MeasureHandovers(1.0, velocity);
    const HandoverJumps plain = MeasureHandovers(0.0, velocity);
    ASSERT_FALSE(eased.jump_mm.empty());
    double eased_max_ratio = 0, plain_max_ratio = 0, eased_mean = 0, plain_mean = 0;
    for (std::size_t i = 0; i < eased.jump_mm.size(); ++i) {
      eased_max_ratio = std::max(eased_max_ratio, eased.jump_mm[i] / eased.bound_mm[i]);
      eased_mean += eased.jump_mm[i] / static_cast<double>(eased.jump_mm.size());
      EXPECT_LT(eased.jump_mm[i], eased.bound_mm[i]) << "switch " << i;
    }
    for (std::size_t i = 0; i < plain.jump_mm.size(); ++i) {
      plain_max_ratio = std::max(plain_max_ratio, plain.jump_mm[i] / plain.bound_mm[i]);
      plain_mean += plain.jump_mm[i] / static_cast<double>(plain.jump_mm.size());
    }
    std::printf(
        "velocity %.0f mm/s: %zu switches, eased jump mean %.3f mm (max %.2f of the 3-sigma "
        "bound), plain switch mean %.3f mm (max %.2f of the bound)\n",
        velocity.norm(), eased.jump_mm.size(), eased_mean, eased_max_ratio, plain_mean,
        plain_max_ratio);
    EXPECT_LT(eased_mean, plain_mean);
  }
}

TEST(Fusion, ChecksAtStartThatEverySourceReachesTheOutputsFrames) {
  const Scene scene;
  // No ReferenceTagsToReference: the camera's body cannot be brought to the reference.
  {
    TransformRepository repository;
    repository.SetStatic("CamAToTracker", scene.cam_a_to_tracker);
    Fusion fusion({TwoSourceConfig(1.0)});
    fusion.AddSource("Polaris", {{"ReferenceToTracker", kNdiWindowS}});
    fusion.AddSource("CamA", {{"ReferenceTagsToCamA", kCameraWindowS}});
    for (const LiveTransformSpec& spec : fusion.Outputs())
      repository.DeclareLive(spec.name, spec.validity_window_s);
    try {
      fusion.Check(repository);
      FAIL() << "accepted a source without a calibration path";
    } catch (const FusionError& e) {
      EXPECT_NE(std::string(e.what()).find("fusion[0].sources[1]: ReferenceTagsToCamA of device "
                                           "\"CamA\" cannot be brought to ReferenceToTracker: "
                                           "ReferenceToReferenceTags has no path"),
                std::string::npos)
          << e.what();
    }
  }
  // The camera does not feed the configured transform.
  {
    TransformRepository repository;
    Fusion fusion({TwoSourceConfig(1.0)});
    fusion.AddSource("Polaris", {{"ReferenceToTracker", kNdiWindowS}});
    fusion.AddSource("CamA", {{"StylusTagsToCamA", kCameraWindowS}});
    try {
      fusion.Check(repository);
      FAIL() << "accepted a source its device does not feed";
    } catch (const FusionError& e) {
      EXPECT_NE(std::string(e.what()).find("fusion[0].sources[1]: device \"CamA\" does not feed "
                                           "ReferenceTagsToCamA (it feeds: StylusTagsToCamA)"),
                std::string::npos)
          << e.what();
    }
  }
  // A device's own transform that is a fused output, not listed as its source.
  {
    FusionConfig config = TwoSourceConfig(1.0);
    config.sources.erase(config.sources.begin());
    Fusion fusion({config});
    try {
      fusion.AddSource("Polaris", {{"ReferenceToTracker", kNdiWindowS}});
      FAIL() << "accepted a pass-through transform named as a fused output";
    } catch (const FusionError& e) {
      EXPECT_NE(std::string(e.what()).find("which is the fused output ReferenceToTracker"),
                std::string::npos)
          << e.what();
    }
  }
}

TEST(Fusion, ATransformOfOneDevicePassesThroughUnchanged) {
  TransformRepository repository;
  Fusion fusion;
  fusion.AddSource("Polaris", {{"StylusToTracker", kNdiWindowS}});
  LiveSample sample;
  sample.transform_name = "StylusToTracker";
  sample.pose.transform = Pose({1, 2, 3}, {4, 5, 6});
  sample.pose.status = PoseStatus::kPartiallyOutOfVolume;
  sample.pose.timestamp_s = 12.5;
  const std::optional<LiveSample> out = fusion.Fuse("Polaris", sample, repository);
  ASSERT_TRUE(out.has_value());
  EXPECT_EQ(out->transform_name, "StylusToTracker");
  EXPECT_EQ(out->pose.status, PoseStatus::kPartiallyOutOfVolume);
  EXPECT_EQ(out->pose.timestamp_s, 12.5);
  EXPECT_TRUE(out->pose.transform.isApprox(sample.pose.transform, 0));
  EXPECT_THROW(fusion.Fuse("CamA", sample, repository), FusionError);
  EXPECT_EQ(fusion.SourceOf("TrackerToStylus"), "Polaris");
}

}  // namespace
}  // namespace ostnav::server
