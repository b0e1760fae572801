// Hybrid tracking end to end in the virtual operating room (issue 6), every piece real and on
// loopback with free ports: the simulated Vicra (sim/ndi_server.h, Combined API over TCP) and two
// simulated 1280x720 cameras whose rendered tag36h11 frames are streamed as OpenIGTLink IMAGE
// (sim/camera_stream.h, on the tracker's scenario clock); a TrackingServer with the NDI device,
// two camera devices (igtl sources, AprilTag detection, IPPE, reprojection covariance) and the
// fusion of ReferenceToTracker from the three sources through CamAToTracker and CamBToTracker
// (configs/calibrations/CamerasToTracker.json, the room's camera poses).
//
// The room is the demo's (configs/sim/demo-room-cameras.json: the Reference static 0.9 m in
// front of the tracker, the cameras 0.65 m from it; here they stream at 10 Hz, not 15, to leave
// CPU for CI beside the test), with a script in scenario time:
//   A [0, 8)      all three sources see the Reference (the server is up after about 2 s);
//   B [8, 11)     the NDI loses it (a dropout): the cameras alone;
//   C [11, 13.5)  the NDI sees it again: all three;
//   D [13.5, ..)  the NDI loses it for good, and from 14 s a hand covers both cameras' views.
// Checked against the scenario's truth: (1) fused in A (and C) is within 0.25 mm RMS and 0.5 mm
// at worst of the truth, and closer and more certain than the NDI's own samples (tapped from the
// devices on their way into the server);
// (2) in B the output stays OK from the cameras, within the cameras' accuracy, with the cameras'
// covariance (about that of all three: with their measured corner noise the cameras are five times
// as certain as the NDI); (3) the switches (A->B, B->C, C->D) do not step beyond the combined
// 3 sigma of the poses before and after (the handover of server/fusion.h); (4) in D, once the
// cameras are covered too, the output goes MISSING.
#include "server/tracking_server.h"

#include "tests/server/ndi_test_support.h"

#include "core/clock.h"
#include "core/device_set_config.h"
#include "core/logging.h"
#include "core/pose_covariance.h"
#include "core/pose_status.h"
#include "core/rigid_transform.h"
#include "server/devices/camera/pose_fusion.h"
#include "server/devices/device_factory.h"
#include "sim/camera_stream.h"
#include "sim/ndi_server.h"
#include "sim/scenario.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

namespace ostnav::server {
namespace {

namespace fs = std::filesystem;

// The script, in scenario seconds (scenario time 0: the simulator's start).
constexpr double kFirstLossS = 8.0;
constexpr double kReturnS = 11.0;
constexpr double kFinalLossS = 13.5;
constexpr double kCoveredS = 14.0;
constexpr double kEndS = 16.0;
constexpr double kHandoverS = 0.25;
// Steady parts start when the handover has settled (eight handover_s) after a switch; the
// checks of a switch start half a second before it.
constexpr double kSettleS = 8 * kHandoverS;
constexpr double kMarginS = 0.5;

const fs::path kSourceDir = OSTNAV_SOURCE_DIR;

std::string RomPath(const std::string& file) {
  return (sim::NdiToolDefinitionsDir() / file).string();
}

// The demo room with the Reference only, the script's dropouts and occluders, and free ports.
std::string ScenarioJson() {
  char text[4096];
  std::snprintf(text, sizeof text, R"({
    "tracker": {"model": "vicra"},
    "seed": 23,
    "tools": [
      {"name": "Reference", "rom": "8700339.rom",
       "motion": {"type": "static",
                  "pose": {"translation_mm": [-40, -60, -900], "rotation_vector_deg": [0, -90, 0]}},
       "dropouts": [[%g, %g], [%g, 1000]]}],
    "cameras": [
      {"name": "CamA",
       "pose": {"translation_mm": [-250, -200, -300],
                "rotation_vector_deg": [-4.4025, 157.7258, 24.2179]},
       "width": 1280, "height": 720, "fx": 1000, "fy": 1000, "cx": 639.5, "cy": 359.5,
       "distortion": [-0.05, 0.02, 0, 0, 0], "rate_hz": 10, "igtl_port": 0,
       "blur_px": 0.8, "noise_grey": 2, "exposure": 1.0,
       "occluders": [{"rect_px": [0, 0, 1280, 720], "reflectance": 0.35,
                      "during": [[%g, 1000]]}]},
      {"name": "CamB",
       "pose": {"translation_mm": [250, -200, -300],
                "rotation_vector_deg": [-4.775, -155.4466, -23.4939]},
       "width": 1280, "height": 720, "fx": 1000, "fy": 1000, "cx": 639.5, "cy": 359.5,
       "distortion": [-0.05, 0.02, 0, 0, 0], "rate_hz": 10, "igtl_port": 0,
       "blur_px": 0.8, "noise_grey": 2, "exposure": 1.0,
       "occluders": [{"rect_px": [0, 0, 1280, 720], "reflectance": 0.35,
                      "during": [[%g, 1000]]}]}],
    "tag_bodies": [{"tool": "Reference", "layout": "%s"}]
  })",
                kFirstLossS, kReturnS, kFinalLossS, kCoveredS, kCoveredS,
                (kSourceDir / "configs/sim/demo-reference-tags.json").c_str());
  return text;
}

// pixel_noise_px 0.09: what the cameras measure of themselves here (the health line: CamA
// 0.087 px, CamB 0.065 px, from about 1500 degrees of freedom of their fits each), rounded up to
// the larger. With the old 0.25 the cameras' covariance was about 3x too large in sd and the
// fused RMS in A 0.075 mm; with 0.09 it is 0.031 mm (the NDI alone 0.18 mm).
// The cameras stream at 10 Hz; their poses' validity window is set to 550 ms (validity_s), not
// the default 250 ms, so that on a loaded 2-core machine (CI building beside the test: renders
// of 50 ms, frames skipped) a late frame is not a MISSING.
std::string CameraJson(const std::string& name, int port) {
  const fs::path calibrations = kSourceDir / "configs/calibrations";
  return R"({"name": ")" + name + R"(", "type": "camera", "camera": {
      "intrinsics": ")" +
         (calibrations / (name + "-intrinsics.json")).string() + R"(",
      "camera_frame": ")" +
         name + R"(",
      "bodies": [")" +
         (kSourceDir / "configs/sim/demo-reference-tags.json").string() + R"("],
      "source": {"type": "igtl", "host": "127.0.0.1", "port": )" +
         std::to_string(port) + R"(, "device_name": ")" + name + R"("},
      "frame_rate_hz": 10, "validity_s": 0.55,
      "detector": {"family": "tag36h11", "decimate": 2, "sigma": 0, "refine_edges": true},
      "pixel_noise_px": 0.09,
      "roi": {"enabled": true, "full_frame_every": 10, "margin_px": 40}}})";
}

// configs/demo-hybrid.json's devices and fusion of the Reference, on the given ports.
std::string DeviceSetJson(int ndi_port, int cam_a_port, int cam_b_port) {
  char handover[32];
  std::snprintf(handover, sizeof handover, "%g", kHandoverS);
  return R"({"devices": [
      {"name": "Polaris", "type": "ndi", "model": "vicra", "transport": "tcp",
       "tcp": {"host": "127.0.0.1", "port": )" +
         std::to_string(ndi_port) + R"(}, "reply_format": "BX"},
      )" +
         CameraJson("CamA", cam_a_port) + ",\n" + CameraJson("CamB", cam_b_port) + R"(],
    "tools": [{"name": "Reference", "device": "Polaris", "rom": ")" +
         RomPath("8700339.rom") + R"("}],
    "fusion": [{"output": "ReferenceToTracker", "handover_s": )" +
         handover + R"(,
                "sources": [{"device": "Polaris", "transform": "ReferenceToTracker"},
                            {"device": "CamA", "transform": "ReferenceToCamA"},
                            {"device": "CamB", "transform": "ReferenceToCamB"}]}],
    "calibrations": [")" +
         (kSourceDir / "configs/calibrations/CamerasToTracker.json").string() + R"("],
    "publish": ["ReferenceToTracker"]})";
}

// What each device delivered on its way into the server (the sources before fusion).
struct TappedSample {
  std::string device;
  double received_s = 0;  // process clock
  TimedPose pose;
};

class SourceLog {
 public:
  void Add(const DeviceFrame& frame) {
    const double now = NowSeconds();
    std::lock_guard<std::mutex> lock(mutex_);
    for (const LiveSample& sample : frame.samples) {
      if (sample.transform_name.rfind("Reference", 0) != 0) continue;
      samples_.push_back({frame.device, now, sample.pose});
    }
  }
  std::vector<TappedSample> samples() {
    std::lock_guard<std::mutex> lock(mutex_);
    return samples_;
  }

 private:
  std::mutex mutex_;
  std::vector<TappedSample> samples_;
};

// A device made by the factory, whose frames are copied into a SourceLog before the server
// takes them.
class TappedDevice : public Device {
 public:
  TappedDevice(std::unique_ptr<Device> device, SourceLog& log)
      : device_(std::move(device)), log_(log) {}
  ~TappedDevice() override { Stop(); }
  const std::string& name() const override { return device_->name(); }
  std::vector<LiveTransformSpec> LiveTransforms() const override {
    return device_->LiveTransforms();
  }
  double FrameRateHz() const override { return device_->FrameRateHz(); }
  void Start(DeviceFrameCallback callback) override {
    device_->Start([this, callback = std::move(callback)](const DeviceFrame& frame) {
      log_.Add(frame);
      callback(frame);
    });
  }
  void Stop() override { device_->Stop(); }
  std::string Health() const override { return device_->Health(); }
  bool Running() const override { return device_->Running(); }

 private:
  std::unique_ptr<Device> device_;
  SourceLog& log_;
};

class PublishedLog {
 public:
  explicit PublishedLog(FrameBus& bus)
      : subscription_(bus.Subscribe([this](const PublishedFrame& frame) {
          std::lock_guard<std::mutex> lock(mutex_);
          frames_.push_back(frame);
        })) {}
  std::vector<PublishedFrame> frames() {
    std::lock_guard<std::mutex> lock(mutex_);
    return frames_;
  }

 private:
  std::mutex mutex_;
  std::vector<PublishedFrame> frames_;
  FrameBus::Subscription subscription_;
};

Eigen::Matrix3d PositionCovariance(const TimedPose& pose) {
  return TransformedPointCovariance(pose.transform, *pose.covariance, Eigen::Vector3d::Zero());
}
double PositionSd(const TimedPose& pose) {
  return std::sqrt(PositionCovariance(pose).trace());
}

struct Stats {
  int n = 0;
  double sum_sq = 0;
  double max = 0;
  std::vector<double> sds;
  Eigen::Vector3d sum_position = Eigen::Vector3d::Zero();
  void Add(double error, double sd, const Eigen::Vector3d& position = Eigen::Vector3d::Zero()) {
    ++n;
    sum_position += position;
    sum_sq += error * error;
    max = std::max(max, error);
    sds.push_back(sd);
  }
  double Rms() const { return n ? std::sqrt(sum_sq / n) : 0; }
  Eigen::Vector3d MeanPosition() const {
    return n ? Eigen::Vector3d(sum_position / n) : sum_position;
  }
  // The median (a frame or two with one camera late, whose covariance is that camera's alone,
  // does not move it).
  double MedianSd() const {
    if (sds.empty()) return 0;
    std::vector<double> sorted = sds;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    return sorted[sorted.size() / 2];
  }
};

std::ostream& operator<<(std::ostream& out, const Stats& s) {
  return out << s.n << " samples, error RMS " << s.Rms() << " mm, max " << s.max
             << " mm, median position sd " << s.MedianSd() << " mm";
}

// The largest step between consecutive OK outputs published in [from_s, to_s) (scenario time),
// as a multiple of the combined sd of the two poses along the step: |d| / sqrt(u^T (C0 + C1) u).
struct Step {
  double ratio = 0;
  double mm = 0;
  double at_s = 0;
  int pairs = 0;
};
Step LargestStep(const std::vector<PublishedFrame>& frames, double start_s, double from_s,
                 double to_s) {
  Step worst;
  for (std::size_t k = 1; k < frames.size(); ++k) {
    const double t = frames[k].time_s - start_s;
    if (t < from_s || t >= to_s) continue;
    const TimedPose& before = frames[k - 1].transforms.at(0).pose;
    const TimedPose& after = frames[k].transforms.at(0).pose;
    if (!before.ok() || !after.ok() || !before.covariance || !after.covariance) continue;
    const Eigen::Vector3d d = after.transform.translation() - before.transform.translation();
    ++worst.pairs;
    if (d.norm() < 1e-12) continue;
    const Eigen::Vector3d u = d.normalized();
    const double sd =
        std::sqrt(u.dot((PositionCovariance(before) + PositionCovariance(after)) * u));
    if (d.norm() / sd > worst.ratio) worst = {d.norm() / sd, d.norm(), t, worst.pairs};
  }
  return worst;
}

TEST(HybridRoom, FusesTheTrackerAndTwoRenderedCamerasHandsOverAndGoesMissingWhenAllAreLost) {
  SetLogLevel(LogLevel::kError);
  const fs::path dir =
      fs::temp_directory_path() / ("ostnav_hybrid_room_" + std::to_string(getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "scenario.json") << ScenarioJson();
  const sim::Scenario scenario = sim::LoadScenario(dir / "scenario.json");
  ASSERT_EQ(scenario.cameras.size(), 2u);
  const Rigid3 truth = scenario.ToolToTracker(0, 0.0);
  const Rigid3 cam_to_tracker[2] = {scenario.CameraToTracker(0), scenario.CameraToTracker(1)};

  // The room: the tracker, then both cameras on its clock, each on a free port.
  sim::NdiServerOptions ndi_options;
  ndi_options.transport = sim::NdiTransport::kTcp;
  ndi_options.port = 0;
  sim::NdiServer simulator(scenario, ndi_options);
  const double start_s = simulator.StartSeconds();
  const auto shared = std::make_shared<const sim::Scenario>(scenario);
  sim::CameraStreamOptions stream_options;
  stream_options.port = 0;
  sim::CameraStream cam_a(shared, 0, start_s, stream_options);
  sim::CameraStream cam_b(shared, 1, start_s, stream_options);

  std::ofstream(dir / "hybrid.json") << DeviceSetJson(simulator.port(), cam_a.port(), cam_b.port());
  const DeviceSetConfig config = LoadDeviceSetConfig(dir / "hybrid.json");
  SourceLog sources;
  TrackingServerOptions options;
  options.devices.ndi.timing = FastTiming();
  options.devices.camera_reconnect.first_delay_s = 0.05;
  options.devices.camera_reconnect.max_delay_s = 0.2;
  options.make_device = [&](const DeviceConfig& device) -> std::unique_ptr<Device> {
    return std::make_unique<TappedDevice>(MakeDevice(device, config, options.devices), sources);
  };
  TrackingServer server(config, options);
  PublishedLog published(server.bus());
  server.Start();

  // The script runs on the simulator's clock: wait (bounded by it) until its end. The sources
  // must all be up well before the first loss, or part A cannot be judged.
  double all_up_s = -1;
  while (NowSeconds() - start_s < kEndS) {
    if (all_up_s < 0) {
      std::map<std::string, int> ok;
      for (const TappedSample& s : sources.samples()) ok[s.device] += s.pose.ok();
      if (ok["Polaris"] > 0 && ok["CamA"] > 0 && ok["CamB"] > 0) all_up_s = NowSeconds() - start_s;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  const std::string health = server.Health();
  server.Stop();
  cam_a.Stop();
  cam_b.Stop();
  simulator.Stop();
  fs::remove_all(dir);
  SetLogLevel(LogLevel::kInfo);

  ASSERT_GT(all_up_s, 0) << "the three sources never all delivered OK\n" << health;
  ASSERT_LT(all_up_s, kFirstLossS - kSettleS - 1.0)
      << "the sources came up too late to judge the fused part (a slow machine: move the "
         "script's times later)\n"
      << health;
  std::cout << "all three sources OK at " << all_up_s << " s; cameras rendered "
            << cam_a.frames_rendered() << " + " << cam_b.frames_rendered() << " frames (skipped "
            << cam_a.frames_skipped() << " + " << cam_b.frames_skipped() << "), "
            << cam_a.mean_render_ms() << " ms per frame\n";
  // The server's health line: each camera's corner noise measured from its own fits (issue 6)
  // beside the configured pixel_noise_px.
  std::cout << "health: " << health << "\n";

  const std::vector<PublishedFrame> frames = published.frames();
  const std::vector<TappedSample> tapped = sources.samples();
  ASSERT_FALSE(frames.empty());
  for (const PublishedFrame& frame : frames)
    ASSERT_EQ(frame.transforms.at(0).name, "ReferenceToTracker");
  auto error_of = [&](const Rigid3& pose) {
    return (pose.translation() - truth.translation()).norm();
  };
  auto in = [&](double t_s, double from_s, double to_s) { return t_s >= from_s && t_s < to_s; };
  const double steady_a_from = all_up_s + kSettleS;
  const double steady_a_to = kFirstLossS;
  const double steady_b_from = kFirstLossS + kSettleS;
  const double steady_b_to = kReturnS;

  // The sources on their own, in the steady parts (by measurement time): the NDI in A, and the
  // two cameras carried into the tracker frame and fused by covariance, as the server would
  // with the cameras alone, in B.
  Stats ndi_a, cameras_b, cam_alone[2];
  std::optional<TimedPose> last_cam[2];
  for (const TappedSample& s : tapped) {
    if (!s.pose.ok() || !s.pose.covariance) continue;
    const double t = s.pose.timestamp_s - start_s;
    if (s.device == "Polaris") {
      if (in(t, steady_a_from, steady_a_to))
        ndi_a.Add(error_of(s.pose.transform), PositionSd(s.pose));
      continue;
    }
    const int c = s.device == "CamA" ? 0 : 1;
    TimedPose in_tracker = s.pose;
    in_tracker.transform = cam_to_tracker[c] * s.pose.transform;
    in_tracker.covariance =
        ComposeCovariance(cam_to_tracker[c], PoseCovariance::Zero(), *s.pose.covariance);
    if (in(t, steady_a_from, steady_b_to))
      cam_alone[c].Add(error_of(in_tracker.transform), PositionSd(in_tracker));
    last_cam[c] = in_tracker;
    if (in(t, steady_b_from, steady_b_to) && last_cam[0] && last_cam[1] &&
        std::abs(last_cam[0]->timestamp_s - last_cam[1]->timestamp_s) < 0.1) {
      const PoseEstimate both =
          FusePoseEstimates({{last_cam[0]->transform, *last_cam[0]->covariance},
                             {last_cam[1]->transform, *last_cam[1]->covariance}});
      TimedPose fused;
      fused.transform = both.transform;
      fused.covariance = both.covariance;
      cameras_b.Add(error_of(both.transform), PositionSd(fused));
    }
  }

  // The server's output, by publication time.
  Stats fused_a, output_b, fused_c;
  int missing_b = 0, ok_d_before_cover = 0, missing_d = 0, ok_d = 0;
  for (const PublishedFrame& frame : frames) {
    const TimedPose& pose = frame.transforms.at(0).pose;
    const double t = frame.time_s - start_s;
    if (pose.ok()) {
      ASSERT_TRUE(pose.covariance.has_value()) << "at " << t << " s";
      // Everywhere: within 5 sigma of its own covariance.
      EXPECT_LT(error_of(pose.transform), 5 * PositionSd(pose)) << "at " << t << " s";
    }
    if (in(t, steady_a_from, steady_a_to) && pose.ok())
      fused_a.Add(error_of(pose.transform), PositionSd(pose), pose.transform.translation());
    if (in(t, kFirstLossS + kMarginS, kReturnS)) {
      // (2) The cameras carry the Reference through the NDI's loss, from its first instant.
      if (!pose.ok()) {
        ++missing_b;
        ADD_FAILURE() << "ReferenceToTracker " << ToString(pose.status) << " at " << t
                      << " s with the cameras seeing it: " << frame.transforms.at(0).reason;
      } else if (t >= steady_b_from) {
        output_b.Add(error_of(pose.transform), PositionSd(pose), pose.transform.translation());
      }
    }
    if (in(t, kReturnS + kSettleS, kFinalLossS) && pose.ok())
      fused_c.Add(error_of(pose.transform), PositionSd(pose), pose.transform.translation());
    if (in(t, kFinalLossS, kCoveredS)) {
      if (pose.ok()) {
        ++ok_d_before_cover;
      } else {
        ADD_FAILURE() << "ReferenceToTracker " << ToString(pose.status) << " at " << t
                      << " s with the cameras seeing it: " << frame.transforms.at(0).reason;
      }
    }
    // (4) Covered too: MISSING within the cameras' validity window (550 ms) and the time to
    // render and deliver the first covered frame.
    if (t >= kCoveredS + 1.0) {
      if (pose.status == PoseStatus::kMissing) {
        ++missing_d;
      } else {
        ++ok_d;
        ADD_FAILURE() << "ReferenceToTracker " << ToString(pose.status) << " at " << t
                      << " s with every source blind";
      }
    }
  }

  std::cout << "(1) all three, fused:   " << fused_a << "\n"
            << "    the NDI alone:        " << ndi_a << "\n"
            << "    CamA alone (A+B):     " << cam_alone[0] << "\n"
            << "    CamB alone (A+B):     " << cam_alone[1] << "\n"
            << "    back, fused (C):      " << fused_c << "\n"
            << "(2) NDI lost, output:     " << output_b << "\n"
            << "    cameras fused here:   " << cameras_b << "\n";

  // (1) Fused: within 0.25 mm RMS and 0.5 mm at worst of the truth, closer to it than the NDI
  // alone, and more certain.
  ASSERT_GT(fused_a.n, 40) << "too few fused frames in A";
  ASSERT_GT(ndi_a.n, 20);
  EXPECT_LT(fused_a.Rms(), 0.25);
  EXPECT_LT(fused_a.max, 0.5);
  EXPECT_LT(fused_a.Rms(), ndi_a.Rms());
  EXPECT_LT(fused_a.MedianSd(), ndi_a.MedianSd());
  ASSERT_GT(fused_c.n, 10) << "too few fused frames in C";
  EXPECT_LT(fused_c.Rms(), 0.25);
  EXPECT_LT(fused_c.max, 0.5);

  // (2) The cameras alone: within their accuracy (issue 6: a millimetre), with their covariance,
  // larger than the fused one.
  ASSERT_GT(output_b.n, 5) << "too few camera-only frames in B";
  ASSERT_GT(cameras_b.n, 5);
  EXPECT_EQ(missing_b, 0);
  EXPECT_LT(output_b.max, 1.0);
  // The fused cameras' covariance: about that of all three (the NDI's sd is five times theirs,
  // and in A the cameras' samples, older than the NDI's newest, are inflated by the motion they
  // may have missed, server/fusion.h), and the two cameras' own fused, which the server inflates
  // the same way (more when frames come late).
  EXPECT_GT(output_b.MedianSd(), 0.7 * fused_a.MedianSd());
  EXPECT_LT(output_b.MedianSd(), 1.5 * fused_a.MedianSd());
  EXPECT_GT(output_b.MedianSd(), 0.95 * cameras_b.MedianSd());
  EXPECT_LT(output_b.MedianSd(), 1.3 * cameras_b.MedianSd());
  // Far below either camera alone (depth along its axis): both cameras are used.
  EXPECT_LT(output_b.MedianSd(), 0.5 * std::min(cam_alone[0].MedianSd(), cam_alone[1].MedianSd()));

  // (3) The switches: no step beyond the combined 3 sigma from just before to a while after.
  const Step lost = LargestStep(frames, start_s, kFirstLossS - kMarginS, kFirstLossS + kSettleS);
  const Step back = LargestStep(frames, start_s, kReturnS - kMarginS, kReturnS + kSettleS);
  const Step lost_again =
      LargestStep(frames, start_s, kFinalLossS - kMarginS, kFinalLossS + kSettleS / 2);
  std::cout << "(3) largest steps (x combined sd): NDI lost " << lost.ratio << " (" << lost.mm
            << " mm at " << lost.at_s << " s, " << lost.pairs << " pairs), NDI back " << back.ratio
            << " (" << back.mm << " mm at " << back.at_s << " s, " << back.pairs
            << " pairs), lost again " << lost_again.ratio << " (" << lost_again.mm << " mm at "
            << lost_again.at_s << " s)\n"
            << "    the sets' estimates differ by (steady B vs A, B vs C): "
            << (output_b.MeanPosition() - fused_a.MeanPosition()).norm() << " mm, "
            << (output_b.MeanPosition() - fused_c.MeanPosition()).norm()
            << " mm (the step an instant switch would make, beside the noise)\n"
            << "(4) after the cameras are covered: " << missing_d << " MISSING, " << ok_d
            << " not; OK frames between the last loss and the cover " << ok_d_before_cover << "\n";
  EXPECT_GT(lost.pairs, 10);
  EXPECT_GT(back.pairs, 10);
  EXPECT_LT(lost.ratio, 3.0);
  EXPECT_LT(back.ratio, 3.0);
  EXPECT_LT(lost_again.ratio, 3.0);

  // (4) The cameras carried it after the last loss until they were covered; then MISSING.
  EXPECT_GT(ok_d_before_cover, 0);
  EXPECT_GT(missing_d, 5);
  EXPECT_EQ(ok_d, 0);
  EXPECT_EQ(server.counters().refused_samples, 0u);
}

}  // namespace
}  // namespace ostnav::server
