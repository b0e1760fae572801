// Fusion in the tracking server: the simulated Vicra (sim/ndi_server.h) over real loopback TCP
// sees the reference, and a stand-in camera device delivers the reference's tag plate,
// ReferenceTagsToCamA, with a known covariance (it stands for a camera device's output). The
// server fuses both into ReferenceToTracker through the calibrations CamAToTracker and
// ReferenceTagsToReference; when the camera loses the tags the NDI keeps the tool tracked with
// its own covariance (the marker fit's), checked against the scenario's ground truth.
#include "server/tracking_server.h"

#include "tests/server/ndi_test_support.h"

#include "core/clock.h"
#include "core/device_set_config.h"
#include "core/pose_covariance.h"
#include "core/rigid_transform.h"
#include "core/transform_repository.h"
#include "ndi/marker_fit_covariance.h"
#include "ndi/rom_file.h"
#include "sim/ndi_server.h"
#include "sim/scenario.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <functional>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

namespace ostnav::server {
namespace {

namespace fs = std::filesystem;

constexpr double kPi = 3.14159265358979323846;

const Rigid3 kCamAToTracker =
    FromRotationVector(Eigen::Vector3d(0, kPi / 4, 0), Eigen::Vector3d(-700, 0, -250));
const Rigid3 kTagsToReference =
    FromRotationVector(Eigen::Vector3d(0, kPi / 2, 0), Eigen::Vector3d(0, 0, 25));

std::string RomPath(const std::string& file) {
  return (sim::NdiToolDefinitionsDir() / file).string();
}

sim::Scenario StaticReference() {
  return sim::ParseScenario(R"({"tracker": {"model": "vicra"}, "seed": 11, "tools": [
      {"name": "Reference", "rom": "8700339.rom",
       "motion": {"type": "static", "pose": {"translation_mm": [-40, -30, -900],
                                             "rotation_vector_deg": [0, -90, 0]}}}]})",
                            fs::path(OSTNAV_SOURCE_DIR) / "test.json");
}

// Stands for a camera device: at 30 Hz, the truth's ReferenceTagsToCamA with noise drawn from
// its covariance, or MISSING while the tags are hidden.
class CameraStandIn : public Device {
 public:
  CameraStandIn(std::string name, Rigid3 tags_to_cam_a, PoseCovariance covariance)
      : name_(std::move(name)), truth_(tags_to_cam_a), covariance_(covariance) {}
  ~CameraStandIn() override { Stop(); }

  const std::string& name() const override { return name_; }
  std::vector<LiveTransformSpec> LiveTransforms() const override {
    return {{"ReferenceTagsToCamA", 0.1}};
  }
  double FrameRateHz() const override { return 30; }
  void Start(DeviceFrameCallback callback) override {
    callback_ = std::move(callback);
    running_ = true;
    thread_ = std::thread([this] { Run(); });
  }
  void Stop() override {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    running_ = false;
  }
  std::string Health() const override { return "stand-in camera"; }
  bool Running() const override { return running_; }

  void SetVisible(bool visible) { visible_ = visible; }

 private:
  void Run() {
    std::mt19937_64 rng(99);
    std::normal_distribution<double> normal(0, 1);
    const Eigen::LLT<PoseCovariance> llt(covariance_);
    while (!stop_) {
      DeviceFrame frame;
      frame.device = name_;
      LiveSample sample;
      sample.transform_name = "ReferenceTagsToCamA";
      sample.pose.timestamp_s = NowSeconds();
      if (visible_) {
        PoseTangent z;
        for (int i = 0; i < 6; ++i) z(i) = normal(rng);
        sample.pose.transform = Se3Exp(llt.matrixL() * z) * truth_;
        sample.pose.status = PoseStatus::kOk;
        sample.pose.covariance = covariance_;
      } else {
        sample.pose.status = PoseStatus::kMissing;
      }
      frame.samples.push_back(sample);
      frame.host_receive_s = sample.pose.timestamp_s;
      callback_(frame);
      std::this_thread::sleep_for(std::chrono::milliseconds(33));
    }
  }

  std::string name_;
  Rigid3 truth_;
  PoseCovariance covariance_;
  DeviceFrameCallback callback_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> running_{false};
  std::atomic<bool> visible_{true};
};

class FrameLog {
 public:
  explicit FrameLog(FrameBus& bus)
      : subscription_(bus.Subscribe([this](const PublishedFrame& frame) {
          std::lock_guard<std::mutex> lock(mutex_);
          frames_.push_back(frame);
          cv_.notify_all();
        })) {}
  // Waits (bounded) until `n` frames came after `from` frames; false on timeout.
  bool WaitForCount(std::size_t n, double timeout_s) {
    std::unique_lock<std::mutex> lock(mutex_);
    return cv_.wait_for(lock, std::chrono::duration<double>(timeout_s),
                        [&] { return frames_.size() >= n; });
  }
  std::vector<PublishedFrame> frames() {
    std::lock_guard<std::mutex> lock(mutex_);
    return frames_;
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<PublishedFrame> frames_;
  FrameBus::Subscription subscription_;
};

TEST(FusionServer, FusesTheTrackerAndACameraAndKeepsTheToolWhenTheCameraLosesIt) {
  const sim::Scenario scenario = StaticReference();
  sim::NdiServerOptions sim_options;
  sim_options.transport = sim::NdiTransport::kTcp;
  sim_options.port = 0;
  sim::NdiServer simulator(scenario, sim_options);
  const Rigid3 truth = scenario.ToolToTracker(0, 0.0);

  // The calibrations as a file the server loads, as a hand-eye wizard would save them.
  const fs::path folder =
      fs::temp_directory_path() / ("ostnav_fusion_server_" + std::to_string(getpid()));
  fs::create_directories(folder);
  {
    TransformRepository calibrations;
    calibrations.SetStatic("CamAToTracker", kCamAToTracker);
    calibrations.SetStatic("ReferenceTagsToReference", kTagsToReference);
    calibrations.SaveStatic(folder / "camera_calibrations.json", "fusion_server_test");
  }
  const std::string replay =
      std::string(OSTNAV_SHARED_DIR) + "/data/plus/TestImages/ReferenceToRASCalibration.igs.mha";
  std::string json = R"({"devices": [{"name": "Polaris", "type": "ndi", "model": "vicra",
      "transport": "tcp", "tcp": {"host": "127.0.0.1", "port": )";
  json += std::to_string(simulator.port()) + R"(}},
      {"name": "CamA", "type": "replay", "file": ")" +
          replay + R"("}],
    "tools": [{"name": "Reference", "device": "Polaris", "rom": ")" +
          RomPath("8700339.rom") + R"("}],
    "calibrations": [")" +
          (folder / "camera_calibrations.json").string() + R"("],
    "publish": ["ReferenceToTracker"],
    "fusion": [{"output": "ReferenceToTracker", "handover_s": 0.2,
                "sources": [{"device": "Polaris", "transform": "ReferenceToTracker"},
                            {"device": "CamA", "transform": "ReferenceTagsToCamA"}]}]})";
  const DeviceSetConfig config = ParseDeviceSetConfig(json, folder / "setup.json");

  Eigen::Matrix<double, 6, 1> sigma;
  sigma << 2e-3, 2e-3, 0.5e-3, 0.12, 0.12, 0.9;
  // On the camera's axes about the body's centre, moved to the camera's origin (a left
  // perturbation in the camera frame, as tests/server/fusion_test.cc explains).
  const Rigid3 tags_to_cam_a = kCamAToTracker.inverse() * truth * kTagsToReference;
  Rigid3 to_centre = Rigid3::Identity();
  to_centre.translation() = tags_to_cam_a.translation();
  const PoseCovariance at_centre = sigma.cwiseAbs2().asDiagonal();
  const PoseCovariance camera_covariance =
      Adjoint(to_centre) * at_centre * Adjoint(to_centre).transpose();
  CameraStandIn* camera = nullptr;
  TrackingServerOptions options;
  options.devices.ndi.timing = FastTiming();
  options.make_device = [&](const DeviceConfig& device) -> std::unique_ptr<Device> {
    if (device.name != "CamA") return nullptr;
    auto stand_in = std::make_unique<CameraStandIn>("CamA", tags_to_cam_a, camera_covariance);
    camera = stand_in.get();
    return stand_in;
  };
  TrackingServer server(config, options);
  ASSERT_NE(camera, nullptr);
  const ndi::MarkerFitCovariance ndi_fit(
      ndi::LoadRomFile(RomPath("8700339.rom")).geometry.markers_mm, 0.25);
  const PoseCovariance ndi_covariance = ndi_fit.InTracker(truth);

  FrameLog log(server.bus());
  server.Start();
  // Both sources for about 1.5 s (some 75 frames at 20 + 30 Hz).
  ASSERT_TRUE(log.WaitForCount(75, 10.0));
  const std::size_t both_end = log.frames().size();
  const double lost_s = NowSeconds();
  camera->SetVisible(false);
  // About 3 s without the camera (NDI frames at 20 Hz, the camera's MISSING reports at 30 Hz).
  ASSERT_TRUE(log.WaitForCount(both_end + 150, 15.0));
  server.Stop();
  const std::vector<PublishedFrame> frames = log.frames();
  fs::remove_all(folder);

  std::size_t fused = 0, ndi_only = 0;
  const double ndi_position_sd =
      std::sqrt(TransformedPointCovariance(truth, ndi_covariance, Eigen::Vector3d::Zero()).trace());
  for (std::size_t k = 0; k + 1 < frames.size(); ++k) {
    const PublishedTransform& t = frames[k].transforms.at(0);
    ASSERT_EQ(t.name, "ReferenceToTracker");
    if (!t.pose.ok()) continue;  // before the first sample
    ASSERT_TRUE(t.pose.covariance.has_value()) << k;
    // Within 5 sigma of its own covariance (the first frames may be the camera's alone).
    const double position_sd = std::sqrt(
        TransformedPointCovariance(truth, *t.pose.covariance, Eigen::Vector3d::Zero()).trace());
    EXPECT_LT((t.pose.transform.translation() - truth.translation()).norm(), 5 * position_sd) << k;
    EXPECT_LT(position_sd, 3.0) << k;
    if (k > 20 && k + 5 < both_end) {
      // Fused: more certain than the NDI alone.
      EXPECT_LT(t.pose.covariance->trace(), 0.9 * ndi_covariance.trace()) << k;
      ++fused;
    }
    // Eight handover time constants (0.2 s) after the loss, the correction is gone.
    if (k > both_end && t.pose.timestamp_s > lost_s + 1.7) {
      // The camera lost the tags: the NDI's own covariance (at the NDI's pose, which the
      // handover correction still moves by a few hundredths of a millimetre).
      const PoseCovariance own = ndi_fit.InTracker(t.pose.transform);
      EXPECT_LT((*t.pose.covariance - own).norm(), 1e-3 * own.norm()) << k;
      EXPECT_LT((t.pose.transform.translation() - truth.translation()).norm(), 5 * ndi_position_sd)
          << k;
      ++ndi_only;
    }
  }
  EXPECT_GT(fused, 30u);
  EXPECT_GT(ndi_only, 30u);
  EXPECT_EQ(server.counters().refused_samples, 0u);
}

TEST(FusionServer, RefusesAtStartASourceWithoutACalibrationPath) {
  const std::string replay =
      std::string(OSTNAV_SHARED_DIR) + "/data/plus/TestImages/ReferenceToRASCalibration.igs.mha";
  std::string json = R"({"devices": [{"name": "Polaris", "type": "ndi", "model": "vicra",
      "transport": "tcp", "tcp": {"host": "127.0.0.1", "port": 1}},
      {"name": "CamA", "type": "replay", "file": ")" +
                     replay + R"("}],
    "tools": [{"name": "Reference", "device": "Polaris", "rom": ")" +
                     RomPath("8700339.rom") + R"("}],
    "publish": ["ReferenceToTracker"],
    "fusion": [{"output": "ReferenceToTracker",
                "sources": [{"device": "Polaris", "transform": "ReferenceToTracker"},
                            {"device": "CamA", "transform": "ReferenceTagsToCamA"}]}]})";
  const DeviceSetConfig config =
      ParseDeviceSetConfig(json, fs::path(OSTNAV_SOURCE_DIR) / "configs" / "test.json");
  TrackingServerOptions options;
  options.make_device = [](const DeviceConfig& device) -> std::unique_ptr<Device> {
    if (device.name != "CamA") return nullptr;
    return std::make_unique<CameraStandIn>("CamA", Rigid3::Identity(), PoseCovariance::Identity());
  };
  try {
    TrackingServer server(config, options);
    FAIL() << "accepted a camera source without CamAToTracker and ReferenceTagsToReference";
  } catch (const TrackingServerError& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "test.json: fusion[0].sources[1]: ReferenceTagsToCamA of device \"CamA\" "
                  "cannot be brought to ReferenceToTracker"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace ostnav::server
