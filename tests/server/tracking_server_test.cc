// The tracking server on the virtual operating room: the simulated NDI tracker (sim/ndi_server.h)
// in this process over real loopback TCP, or ostnav-sim as a child process as in the demo. A
// FrameBus subscriber sees what every sink would see; the values are checked against the
// scenario's ground truth (Scenario::ToolToTracker, what sim/ground_truth.h records).
#include "server/tracking_server.h"

#include "tests/server/ndi_test_support.h"

#include "calibration/hmd_compensation.h"
#include "core/clock.h"
#include "core/device_set_config.h"
#include "core/logging.h"
#include "core/rigid_transform.h"
#include "core/tcp.h"
#include "core/transform_repository.h"
#include "server/devices/ndi/ndi_device.h"
#include "sim/ndi_server.h"
#include "sim/scenario.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

namespace ostnav::server {
namespace {

namespace fs = std::filesystem;

// The simulated stylus tip, as in configs/calibrations/StylusTipToStylus.json.
const Eigen::Vector3d kTipInStylus(12.5, -4.0, -158.0);

std::string RomPath(const std::string& file) {
  return (sim::NdiToolDefinitionsDir() / file).string();
}

// A Vicra scene: the reference and the stylus static, facing the tracker, well inside the
// volume; `extra_tools` adds more (JSON objects, each with a leading comma).
sim::Scenario StaticScenario(const std::string& extra_tools = "", const std::string& faults = "") {
  std::string json = R"({"tracker": {"model": "vicra"}, "seed": 5, "tools": [
      {"name": "Reference", "rom": "8700339.rom",
       "motion": {"type": "static", "pose": {"translation_mm": [-40, -30, -900],
                                             "rotation_vector_deg": [0, -90, 0]}}},
      {"name": "Stylus", "rom": "8700340.rom",
       "motion": {"type": "static", "pose": {"translation_mm": [60, 40, -950],
                                             "rotation_vector_deg": [5, -80, 10]}}})";
  json += extra_tools;
  json += "]";
  if (!faults.empty()) json += R"(, "faults": )" + faults;
  json += "}";
  return sim::ParseScenario(json, fs::path(OSTNAV_SOURCE_DIR) / "test.json");
}

std::unique_ptr<sim::NdiServer> StartSimulator(const sim::Scenario& scenario, int port = 0) {
  sim::NdiServerOptions options;
  options.transport = sim::NdiTransport::kTcp;
  options.port = port;
  return std::make_unique<sim::NdiServer>(scenario, options);
}

// A device set for the simulated Vicra on `port`: Reference and Stylus (plus `extra_tools`),
// the stylus tip calibration, and `publish` (a JSON array). `device_extra` is spliced into the
// device object (", \"simulate\": \"default\"").
DeviceSetConfig Config(int port, const std::string& publish, const std::string& extra_tools = "",
                       const std::string& calibrations = "", const std::string& rest = "",
                       const std::string& device_extra = "") {
  std::string json = R"({"devices": [{"name": "Polaris", "type": "ndi", "model": "vicra",
      "transport": "tcp", "tcp": {"host": "127.0.0.1", "port": )";
  json += std::to_string(port) + "}" + device_extra + R"(}],
    "tools": [{"name": "Reference", "device": "Polaris", "rom": ")";
  json += RomPath("8700339.rom") + R"("},
              {"name": "Stylus", "device": "Polaris", "rom": ")";
  json += RomPath("8700340.rom") + "\"}" + extra_tools + R"(],
    "calibrations": ["calibrations/StylusTipToStylus.json")";
  json += calibrations + R"(],
    "publish": )";
  json += publish + rest + "}";
  return ParseDeviceSetConfig(json, fs::path(OSTNAV_SOURCE_DIR) / "configs" / "test.json");
}

TrackingServerOptions FastOptions() {
  TrackingServerOptions options;
  options.devices.ndi.timing = FastTiming();
  return options;
}

// Every published frame, kept for the checks; tests wait on it with a bound.
class FrameCollector {
 public:
  explicit FrameCollector(FrameBus& bus)
      : subscription_(bus.Subscribe([this](const PublishedFrame& frame) {
          std::lock_guard<std::mutex> lock(mutex_);
          frames_.push_back(frame);
          cv_.notify_all();
        })) {}
  bool WaitFor(const std::function<bool(const std::vector<PublishedFrame>&)>& done,
               double timeout_s) {
    std::unique_lock<std::mutex> lock(mutex_);
    return cv_.wait_for(lock, std::chrono::duration<double>(timeout_s),
                        [&] { return done(frames_); });
  }
  std::vector<PublishedFrame> frames() {
    std::lock_guard<std::mutex> lock(mutex_);
    return frames_;
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<PublishedFrame> frames_;
  FrameBus::Subscription subscription_;  // last: unsubscribes before the members go
};

bool AllOk(const PublishedFrame& frame) {
  return !frame.transforms.empty() &&
         std::all_of(frame.transforms.begin(), frame.transforms.end(),
                     [](const PublishedTransform& t) { return t.pose.ok(); });
}
bool NoneOk(const PublishedFrame& frame) {
  return std::none_of(frame.transforms.begin(), frame.transforms.end(),
                      [](const PublishedTransform& t) { return t.pose.ok(); });
}

// At least n frames after the first all-OK one from the device, all OK.
auto OkDeviceFrames(std::size_t n) {
  return [n](const std::vector<PublishedFrame>& frames) {
    std::size_t ok = 0;
    for (const PublishedFrame& f : frames) ok += f.trigger == "Polaris" && AllOk(f);
    return ok >= n;
  };
}

// The invariant of every test: an OK transform is never older than its validity window at the
// time it is published (a stale pose is never presented as valid), and a non-OK one says why.
void ExpectNothingStaleIsOk(const std::vector<PublishedFrame>& frames, double window_s) {
  for (const PublishedFrame& frame : frames) {
    for (const PublishedTransform& t : frame.transforms) {
      if (t.pose.ok()) {
        EXPECT_LE(frame.time_s - t.pose.timestamp_s, window_s + 1e-9)
            << t.name << " OK but stale in frame " << frame.sequence;
        EXPECT_TRUE(t.reason.empty());
      } else {
        EXPECT_FALSE(t.reason.empty()) << t.name << " in frame " << frame.sequence;
      }
    }
  }
}

TEST(TrackingServer, PublishesEveryToolAtTheDeviceRateWithTheTruthAndTheStylusTip) {
  const sim::Scenario scenario = StaticScenario();
  auto simulator = StartSimulator(scenario);
  TrackingServer server(Config(simulator->port(), R"(["StylusToTracker", "ReferenceToTracker",
                                                      "StylusTipToReference"])"),
                        FastOptions());
  EXPECT_EQ(
      server.published_names(),
      (std::vector<std::string>{"StylusToTracker", "ReferenceToTracker", "StylusTipToReference"}));
  EXPECT_NEAR(server.watchdog_window_s(), 0.15, 1e-12);  // Vicra: 2 x 50 ms + 50 ms
  FrameCollector collector(server.bus());
  server.Start();
  ASSERT_TRUE(collector.WaitFor(OkDeviceFrames(60), 10.0));
  server.Stop();
  const std::vector<PublishedFrame> frames = collector.frames();
  ExpectNothingStaleIsOk(frames, server.watchdog_window_s());

  // Names in the configured order, sequence numbers one apart.
  for (std::size_t k = 0; k < frames.size(); ++k) {
    ASSERT_EQ(frames[k].transforms.size(), 3u);
    EXPECT_EQ(frames[k].transforms[0].name, "StylusToTracker");
    EXPECT_EQ(frames[k].transforms[1].name, "ReferenceToTracker");
    EXPECT_EQ(frames[k].transforms[2].name, "StylusTipToReference");
    if (k > 0) {
      EXPECT_EQ(frames[k].sequence, frames[k - 1].sequence + 1);
    }
  }

  // The device rate: between the first and the last OK device frame, one frame per 50 ms
  // measurement (the sample times come from the device's frame numbers), none missed or doubled.
  std::vector<double> times;
  for (const PublishedFrame& f : frames) {
    if (f.trigger == "Polaris" && AllOk(f)) times.push_back(f.transforms[0].pose.timestamp_s);
  }
  ASSERT_GE(times.size(), 60u);
  const double span_s = times.back() - times.front();
  const double expected = span_s * 20.0 + 1;
  OSTNAV_LOG_INFO("measured: " << times.size() << " OK device frames over " << span_s
                               << " s of device time (" << expected << " at 20 Hz), "
                               << frames.size() << " frames in all");
  // Each measurement once (none doubled); at least 90% of them (a loaded machine may poll late
  // enough for the device to move on), and the median spacing is the device's 50 ms.
  EXPECT_LE(static_cast<double>(times.size()), expected + 1);
  EXPECT_GE(static_cast<double>(times.size()), 0.9 * expected);
  std::vector<double> spacing;
  for (std::size_t k = 1; k < times.size(); ++k) {
    spacing.push_back(times[k] - times[k - 1]);
    EXPECT_GT(spacing.back(), 0.04) << "frame " << k << " came twice";
  }
  std::nth_element(spacing.begin(), spacing.begin() + spacing.size() / 2, spacing.end());
  EXPECT_NEAR(spacing[spacing.size() / 2], 0.05, 0.005);

  // Values against the truth: the tools within the Vicra's noise, the tip composed from them.
  const Rigid3 reference_truth = scenario.ToolToTracker(0, 0.0);
  const Rigid3 stylus_truth = scenario.ToolToTracker(1, 0.0);
  const Rigid3 tip_to_stylus = Rigid3(Eigen::Translation3d(kTipInStylus));
  const Eigen::Vector3d tip_in_reference_truth =
      (reference_truth.inverse() * stylus_truth * tip_to_stylus).translation();
  double sum_squared_tip_mm = 0;
  int ok = 0;
  for (const PublishedFrame& f : frames) {
    if (!AllOk(f)) continue;
    ++ok;
    const Rigid3& stylus = f.transforms[0].pose.transform;
    const Rigid3& reference = f.transforms[1].pose.transform;
    const Rigid3& tip = f.transforms[2].pose.transform;
    EXPECT_LT((stylus.translation() - stylus_truth.translation()).norm(), 1.0);
    EXPECT_LT((reference.translation() - reference_truth.translation()).norm(), 1.0);
    EXPECT_LT(DegreesFromRadians(RotationAngleBetween(stylus.rotation(), stylus_truth.rotation())),
              1.0);
    // What the server composed is exactly the composition of what it published.
    const Rigid3 composed = reference.inverse() * stylus * tip_to_stylus;
    EXPECT_LT((tip.matrix() - composed.matrix()).cwiseAbs().maxCoeff(), 1e-9);
    const double tip_error_mm = (tip.translation() - tip_in_reference_truth).norm();
    // 158 mm from the markers, the Vicra's rotation noise (a few tenths of a degree) shows.
    EXPECT_LT(tip_error_mm, 4.0);
    sum_squared_tip_mm += tip_error_mm * tip_error_mm;
  }
  EXPECT_LT(std::sqrt(sum_squared_tip_mm / std::max(ok, 1)), 2.0);
  OSTNAV_LOG_INFO("measured: StylusTipToReference error RMS "
                  << std::sqrt(sum_squared_tip_mm / std::max(ok, 1)) << " mm over " << ok
                  << " frames");

  // Stop: the last frame says MISSING for everything.
  EXPECT_TRUE(NoneOk(frames.back()));
  EXPECT_EQ(server.counters().refused_samples, 0u);
  EXPECT_NE(server.Health().find("Polaris: NDI vicra"), std::string::npos) << server.Health();
  EXPECT_NE(server.HealthJson().find("\"refused_samples\":0"), std::string::npos);
}

TEST(TrackingServer, ALostTrackerGoesMissingAndComesBackOkOnANewSimulator) {
  const sim::Scenario scenario = StaticScenario();
  auto simulator = StartSimulator(scenario);
  const int port = simulator->port();
  TrackingServer server(Config(port, R"(["StylusTipToReference", "ReferenceToTracker"])"),
                        FastOptions());
  FrameCollector collector(server.bus());
  server.Start();
  ASSERT_TRUE(collector.WaitFor(OkDeviceFrames(10), 10.0));

  // The tracker goes away: every transform MISSING, published even though no device frame comes.
  const std::size_t before_loss = collector.frames().size();
  const double lost_s = NowSeconds();
  simulator.reset();
  const double gone_s = NowSeconds();  // nothing measured after this
  auto missing_for = [&](double seconds) {
    return [&, seconds](const std::vector<PublishedFrame>& frames) {
      return !frames.empty() && frames.back().time_s > lost_s + seconds && NoneOk(frames.back());
    };
  };
  ASSERT_TRUE(collector.WaitFor(missing_for(0.5), 5.0));

  // A new simulator on the same port: the driver reconnects, everything OK again.
  simulator = StartSimulator(scenario, port);
  const std::size_t before_return = collector.frames().size();
  ASSERT_TRUE(collector.WaitFor(
      [&](const std::vector<PublishedFrame>& frames) {
        return frames.size() > before_return + 5 && AllOk(frames.back());
      },
      10.0));
  server.Stop();

  const std::vector<PublishedFrame> frames = collector.frames();
  ExpectNothingStaleIsOk(frames, server.watchdog_window_s());
  // Once the window after the loss has passed, nothing is OK until the tracker is back; the
  // watchdog kept publishing meanwhile.
  int watchdog_frames = 0;
  for (std::size_t k = before_loss; k < before_return; ++k) {
    if (frames[k].time_s > gone_s + server.watchdog_window_s()) {
      EXPECT_TRUE(NoneOk(frames[k])) << "frame " << frames[k].sequence;
    }
    watchdog_frames += frames[k].trigger == "watchdog";
  }
  EXPECT_GT(watchdog_frames, 0);
  const auto* device = dynamic_cast<const NdiDevice*>(server.devices()[0].get());
  ASSERT_NE(device, nullptr);
  EXPECT_GE(device->counters()->losses, 1u);
  EXPECT_GE(device->counters()->reconnects, 1u);
  OSTNAV_LOG_INFO("measured: " << watchdog_frames << " watchdog frames during the outage; "
                               << server.Health());
}

TEST(TrackingServer, AStalledTrackerIsMissingWithinTheWindowThroughTheWatchdog) {
  // The device answers nothing from 1 s to 3 s: no frame arrives, the watchdog publishes.
  const sim::Scenario scenario = StaticScenario("", R"({"stall": {"at_s": 1.0, "seconds": 2.0}})");
  auto simulator = StartSimulator(scenario);
  TrackingServerOptions options = FastOptions();
  options.devices.ndi.timing.loss_timeouts = 5;  // 5 x 0.2 s before the driver gives up
  TrackingServer server(Config(simulator->port(), R"(["StylusToTracker"])"), options);
  FrameCollector collector(server.bus());
  server.Start();
  ASSERT_TRUE(collector.WaitFor(
      [](const std::vector<PublishedFrame>& frames) {
        return std::any_of(frames.begin(), frames.end(), [](const PublishedFrame& f) {
          return f.trigger == "watchdog" && NoneOk(f) &&
                 f.transforms[0].reason.find("stale") != std::string::npos;
        });
      },
      6.0));
  server.Stop();
  const std::vector<PublishedFrame> frames = collector.frames();
  ExpectNothingStaleIsOk(frames, server.watchdog_window_s());
  // The last OK sample before the stall: every later frame within the stall is MISSING once its
  // window has passed, and the first watchdog frame saying so comes before the driver's own
  // loss report (1 s later).
  // (Before the first OK frame the watchdog publishes "no sample yet": skipped.)
  double last_ok_s = 0;
  std::size_t k = 0;
  for (; k < frames.size(); ++k) {
    if (frames[k].transforms[0].pose.ok()) last_ok_s = frames[k].transforms[0].pose.timestamp_s;
    if (last_ok_s > 0 && frames[k].trigger == "watchdog" && NoneOk(frames[k])) break;
  }
  ASSERT_LT(k, frames.size());
  ASSERT_GT(last_ok_s, 0);
  EXPECT_GT(frames[k].time_s, last_ok_s + server.watchdog_window_s() - 1e-9);
  EXPECT_NE(frames[k].transforms[0].reason.find("stale"), std::string::npos)
      << frames[k].transforms[0].reason;
  OSTNAV_LOG_INFO("measured: the watchdog published MISSING "
                  << frames[k].time_s - last_ok_s << " s after the last OK sample (window "
                  << server.watchdog_window_s() << " s)");
}

TEST(TrackingServer, RefusesAtStartAPublishedTransformWithoutAPath) {
  try {
    TrackingServer server(Config(1, R"(["StylusToTracker", "NeedleTipToReference"])"));
    FAIL() << "accepted a transform nothing defines";
  } catch (const TrackingServerError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("configs/test.json: publish[1]: NeedleTipToReference cannot be "
                           "computed: no path from NeedleTip to Reference: frame NeedleTip is "
                           "unknown (known frames: Reference, Stylus, StylusTip, Tracker)"),
              std::string::npos)
        << message;
  }
}

TEST(TrackingServer, RefusesTwoDevicesFeedingOneTransform) {
  // A replay of a PLUS recording that holds StylusToTracker, beside the tracker's own Stylus.
  const std::string replay =
      std::string(OSTNAV_SHARED_DIR) + "/data/plus/TestImages/ReferenceToRASCalibration.igs.mha";
  std::string json = R"({"devices": [
      {"name": "Polaris", "type": "ndi", "model": "vicra", "transport": "tcp",
       "tcp": {"host": "127.0.0.1", "port": 1}},
      {"name": "Recording", "type": "replay", "file": ")" +
                     replay + R"("}],
    "tools": [{"name": "Stylus", "device": "Polaris", "rom": ")" +
                     RomPath("8700340.rom") + R"("}],
    "publish": ["StylusToTracker"]})";
  const DeviceSetConfig config =
      ParseDeviceSetConfig(json, fs::path(OSTNAV_SOURCE_DIR) / "configs" / "test.json");
  try {
    TrackingServer server(config);
    FAIL() << "accepted two sources of StylusToTracker";
  } catch (const TrackingServerError& e) {
    EXPECT_NE(std::string(e.what()).find("the live transform StylusToTracker is fed by two "
                                         "devices, \"Polaris\" and \"Recording\": to fuse "
                                         "them, list both as sources of one output in "
                                         "\"fusion\""),
              std::string::npos)
        << e.what();
  }
}

// B2 for an HMD tool beside the patient reference, from a display calibration and a model
// registration saved as a calibration file.
TEST(TrackingServer, PublishesB2EqualToTheHmdCompensationOnTheSameInputs) {
  const sim::Scenario scenario = StaticScenario(R"(,
      {"name": "HMD", "rom": "8700449.rom", "dropouts": [[1.5, 100]],
       "motion": {"type": "static", "pose": {"translation_mm": [-20, 90, -1000],
                                             "rotation_vector_deg": [0, -90, 0]}}})");
  auto simulator = StartSimulator(scenario);

  const fs::path folder =
      fs::temp_directory_path() / ("ostnav_tracking_server_b2_" + std::to_string(::getpid()));
  fs::create_directories(folder);
  const Rigid3 vcs_to_hmd =
      FromRotationVector(Eigen::Vector3d(0.1, -0.2, 0.3), Eigen::Vector3d(30, -15, 60));
  const Rigid3 model_to_reference =
      FromRotationVector(Eigen::Vector3d(-0.4, 0.2, 0.1), Eigen::Vector3d(5, 120, -40));
  {
    TransformRepository calibrations;
    calibrations.SetStatic("VcsToHMD", vcs_to_hmd);
    calibrations.SetStatic("ModelToReference", model_to_reference);
    calibrations.SaveStatic(folder / "hmd.json", "tracking_server_test");
  }
  const DeviceSetConfig config =
      Config(simulator->port(), R"(["HMDToTracker", "ReferenceToTracker"])",
             R"(, {"name": "HMD", "device": "Polaris", "rom": ")" + RomPath("8700449.rom") + "\"}",
             ", \"" + (folder / "hmd.json").string() + "\"",
             R"(, "hmd": {"hmd_tool": "HMD", "patient_tool": "Reference",
                         "display_calibration": "VcsToHMD",
                         "model_registration": "ModelToReference"})");
  TrackingServer server(config, FastOptions());
  EXPECT_EQ(server.published_names(),
            (std::vector<std::string>{"HMDToTracker", "ReferenceToTracker", "ModelToVcs"}));
  FrameCollector collector(server.bus());
  server.Start();
  // OK while the HMD is seen, then (dropout from 1.5 s) MISSING with the HMD.
  ASSERT_TRUE(collector.WaitFor(
      [](const std::vector<PublishedFrame>& frames) {
        bool seen_ok = false;
        for (const PublishedFrame& f : frames) {
          seen_ok = seen_ok || AllOk(f);
          if (seen_ok && f.trigger == "Polaris" && f.transforms[1].pose.ok() &&
              !f.transforms[0].pose.ok()) {
            return true;
          }
        }
        return false;
      },
      10.0));
  server.Stop();
  fs::remove_all(folder);

  const std::vector<PublishedFrame> frames = collector.frames();
  ExpectNothingStaleIsOk(frames, server.watchdog_window_s());
  int ok = 0, missing = 0;
  for (const PublishedFrame& f : frames) {
    const TimedPose& hmd = f.transforms[0].pose;
    const TimedPose& reference = f.transforms[1].pose;
    const PublishedTransform& b2 = f.transforms[2];
    ASSERT_EQ(b2.name, "ModelToVcs");
    const TimedPose expected =
        calibration::ModelToVcs(model_to_reference, vcs_to_hmd, hmd, reference);
    EXPECT_EQ(b2.pose.status, expected.status);
    if (hmd.ok() && reference.ok()) {
      ++ok;
      EXPECT_TRUE(b2.pose.ok());
      EXPECT_LT((b2.pose.transform.matrix() - expected.transform.matrix()).cwiseAbs().maxCoeff(),
                1e-9);
      EXPECT_DOUBLE_EQ(b2.pose.timestamp_s, expected.timestamp_s);
    } else {
      ++missing;
      EXPECT_FALSE(b2.pose.ok());
      EXPECT_FALSE(b2.reason.empty());
      if (hmd.status == PoseStatus::kMissing) {
        EXPECT_EQ(b2.pose.status, PoseStatus::kMissing);
      }
    }
  }
  EXPECT_GT(ok, 5);
  EXPECT_GT(missing, 0);
}

TEST(TrackingServer, RefusesB2WhoseCalibrationIsNotLoaded) {
  const DeviceSetConfig config = Config(
      1, R"(["StylusToTracker"])",
      R"(, {"name": "HMD", "device": "Polaris", "rom": ")" + RomPath("8700449.rom") + "\"}", "",
      R"(, "hmd": {"hmd_tool": "HMD", "patient_tool": "Reference",
                         "display_calibration": "VcsToHMD",
                         "model_registration": "ModelToReference"})");
  try {
    TrackingServer server(config);
    FAIL() << "accepted B2 without its display calibration";
  } catch (const TrackingServerError& e) {
    EXPECT_NE(std::string(e.what()).find("hmd.display_calibration: VcsToHMD cannot be computed: "
                                         "no path from Vcs to HMD: frame Vcs is unknown"),
              std::string::npos)
        << e.what();
  }
}

// As in the demo: the server starts ostnav-sim itself (the program beside this test binary,
// bin/ostnav-sim) and stops it with itself.
TEST(TrackingServer, StartsTheSimulatorAsAChildProcessWhenTheConfigSimulates) {
  int port = 0;
  {
    TcpListener probe(0);  // a free port for the child to listen on
    port = probe.port();
  }
  TrackingServer server(
      Config(port, R"(["StylusTipToReference"])", "", "", "", R"(, "simulate": "default")"),
      FastOptions());
  FrameCollector collector(server.bus());
  server.Start();
  const auto* device = dynamic_cast<const NdiDevice*>(server.devices()[0].get());
  ASSERT_NE(device, nullptr);
  EXPECT_EQ(device->simulator_address(), "127.0.0.1:" + std::to_string(port));
  const bool tracked = collector.WaitFor(OkDeviceFrames(10), 10.0);
  server.Stop();
  ASSERT_TRUE(tracked);
  EXPECT_TRUE(NoneOk(collector.frames().back()));
  // The child is gone: its port refuses connections.
  EXPECT_THROW(TcpConnect("127.0.0.1", port, 0.5), std::exception);
}

TEST(SimProcess, ReportsASimulatorThatCannotServe) {
  // ostnav-sim exits 1 on a scenario file it cannot read: the error says so.
  try {
    SimProcess sim({"--tcp", "127.0.0.1:0", "--scenario", "/nonexistent/scenario.json"});
    FAIL() << "started on a missing scenario";
  } catch (const SimProcessError& e) {
    EXPECT_NE(std::string(e.what()).find("exited with code 1 before it served"), std::string::npos)
        << e.what();
  }
  SimProcessOptions options;
  options.executable = "/nonexistent/ostnav-sim";
  EXPECT_THROW(SimProcess({"--pty"}, options), SimProcessError);
}

}  // namespace
}  // namespace ostnav::server
