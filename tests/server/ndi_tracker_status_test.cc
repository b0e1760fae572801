// The NDI driver against the simulated Vega over a real loopback TCP socket: a configured
// measurement volume selected at bring-up (and one the device lacks refused), a tool partly out
// of the volume delivered not OK, and a handle the device reports DISABLED delivered not OK, never
// with a stale OK pose. Helpers are copied from ndi_tracker_test.cc (kept separate on purpose).
#include "core/logging.h"
#include "server/devices/ndi/ndi_tracker.h"

#include "sim/ndi_device.h"
#include "sim/ndi_server.h"
#include "sim/scenario.h"
#include "sim/tracker_model.h"
#include "tests/server/ndi_test_support.h"

#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace ostnav::server {
namespace {

// A reference 1.3 m deep (inside the Vega's pyramid, which starts at 0.95 m) and a stylus at
// `stylus_translation`, both static and facing the tracker (the .rom marker normals are the
// tool's +x; -90 degrees about y turns them to the tracker's +z).
std::string ScenarioJson(const std::string& stylus_translation, const std::string& stylus_extra) {
  std::string json = R"({"tracker": {"model": "vega"}, "seed": 5, "tools": [
      {"name": "Reference", "rom": "8700339.rom",
       "motion": {"type": "static", "pose": {"translation_mm": [-40, -30, -1300],
                                             "rotation_vector_deg": [0, -90, 0]}}},
      {"name": "Stylus", "rom": "8700340.rom",
       "motion": {"type": "static", "pose": {"translation_mm": )";
  json += stylus_translation;
  json += R"(, "rotation_vector_deg": [0, -90, 0]}})";
  json += stylus_extra;
  json += "}]}";
  return json;
}

sim::Scenario MakeScenario(const std::string& json) {
  return sim::ParseScenario(json, std::filesystem::path(OSTNAV_SOURCE_DIR) / "test.json");
}

NdiDeviceConfig TcpConfig(int port) {
  NdiDeviceConfig config;
  config.model = NdiModel::kVega;
  config.transport = NdiTransport::kTcp;
  config.tcp = NdiTcpConfig{"127.0.0.1", port};
  return config;
}

sim::NdiServerOptions TcpOptions() {
  sim::NdiServerOptions options;
  options.transport = sim::NdiTransport::kTcp;
  options.port = 0;  // a free port
  return options;
}

TEST(NdiTrackerStatus, SelectsTheConfiguredVolumeAndRefusesOneTheDeviceLacks) {
  const sim::Scenario scenario = MakeScenario(ScenarioJson("[60, 40, -1200]", ""));
  {
    sim::NdiServer server(scenario, TcpOptions());
    NdiDeviceConfig config = TcpConfig(server.port());
    config.volume = 1;
    FrameLog log;
    NdiTracker tracker(config, RealTools(), log.Callback(), FastTiming());
    tracker.Start();
    ASSERT_TRUE(log.WaitFor(CountFrames(5), 5.0));
    EXPECT_TRUE(tracker.tracking());
    tracker.Stop();
    EXPECT_EQ(server.volumes_selected(), 1);  // by SET, so no VSEL fallback was needed
    EXPECT_EQ(server.selected_volume(), 1);
    EXPECT_EQ(Tool(log.frames()[2], "Stylus").tool_to_tracker.status, PoseStatus::kOk);
  }
  {
    // Volume 2 does not exist: SET (ERROR36) and VSEL (ERROR24) are refused, so bring-up fails
    // and is retried; no pose is ever delivered OK.
    sim::NdiServer server(scenario, TcpOptions());
    NdiDeviceConfig config = TcpConfig(server.port());
    config.volume = 2;
    FrameLog log;
    NdiTracker tracker(config, RealTools(), log.Callback(), FastTiming());
    tracker.Start();
    const bool any_ok = log.WaitFor(
        [](const Frames& frames) {
          for (const auto& frame : frames) {
            for (const NdiToolMeasurement& m : frame) {
              if (m.tool_to_tracker.ok()) return true;
            }
          }
          return false;
        },
        1.0);
    EXPECT_FALSE(tracker.tracking());
    tracker.Stop();
    EXPECT_FALSE(any_ok);
    EXPECT_EQ(server.volumes_selected(), 0);
    EXPECT_EQ(server.selected_volume(), 1);
    EXPECT_GT(server.clients_accepted(), 0);
  }
}

// The stylus x offset (at the scenario's depth) at which the simulator's own volume model says
// some of its markers are outside and too few inside: the ground truth for the next test.
std::optional<double> PartiallyOutsideOffsetMm(const sim::Scenario& scenario) {
  const Rigid3 stylus_to_tracker = scenario.ToolToTracker(1, 0.0);
  const ndi::ToolGeometry& geometry = scenario.tools[1].geometry;
  for (double dx_mm = 0; dx_mm < 2000; dx_mm += 1) {
    std::vector<Eigen::Vector3d> markers_in_tracker;
    for (const Eigen::Vector3d& marker : geometry.markers_mm) {
      markers_in_tracker.push_back(stylus_to_tracker * marker + Eigen::Vector3d(dx_mm, 0, 0));
    }
    if (sim::ClassifyMarkers(scenario.tracker.volume, markers_in_tracker,
                             geometry.minimum_markers) == sim::VolumeState::kPartiallyOutside) {
      return dx_mm;
    }
  }
  return std::nullopt;
}

TEST(NdiTrackerStatus, AToolPartlyOutOfTheVolumeIsNotOk) {
  const std::optional<double> dx_mm =
      PartiallyOutsideOffsetMm(MakeScenario(ScenarioJson("[0, 0, -1300]", "")));
  ASSERT_TRUE(dx_mm.has_value());
  std::string translation = "[";
  translation += std::to_string(*dx_mm);
  translation += ", 0, -1300]";
  const sim::Scenario scenario = MakeScenario(ScenarioJson(translation, ""));
  OSTNAV_LOG_INFO("measured: stylus partly out of the Vega volume at x = " << *dx_mm << " mm");

  sim::NdiServer server(scenario, TcpOptions());
  FrameLog log;
  NdiTracker tracker(TcpConfig(server.port()), RealTools(), log.Callback(), FastTiming());
  tracker.Start();
  ASSERT_TRUE(log.WaitFor(CountFrames(10), 5.0));
  tracker.Stop();
  const Frames frames = log.frames();
  for (std::size_t k = 0; k + 1 < frames.size(); ++k) {  // the last is Stop's all-MISSING
    const NdiToolMeasurement& stylus = Tool(frames[k], "Stylus");
    // BX 0801 asks for out-of-volume poses: the pose comes, flagged (0xB1 -> not OK).
    EXPECT_EQ(stylus.tool_to_tracker.status, PoseStatus::kPartiallyOutOfVolume) << k;
    EXPECT_FALSE(stylus.tool_to_tracker.ok());
    EXPECT_TRUE(stylus.port_status.partially_out_of_volume());
    EXPECT_FALSE(stylus.port_status.out_of_volume());
    EXPECT_EQ(Tool(frames[k], "Reference").tool_to_tracker.status, PoseStatus::kOk);
  }
}

TEST(NdiTrackerStatus, AHandleTheDeviceDisablesIsNeverDeliveredOk) {
  // The device reports the stylus's handle DISABLED from 1.5 s of scenario time on (bring-up
  // over loopback takes a small fraction of that).
  const sim::Scenario scenario =
      MakeScenario(ScenarioJson("[60, 40, -1200]", R"(, "disabled": [[1.5, 1000]])"));
  sim::NdiServer server(scenario, TcpOptions());
  FrameLog log;
  NdiTracker tracker(TcpConfig(server.port()), RealTools(), log.Callback(), FastTiming());
  tracker.Start();
  // Until 10 frames have come since the stylus stopped being OK (bounded).
  const bool enough = log.WaitFor(
      [](const Frames& frames) {
        int not_ok_after_ok = 0;
        bool seen_ok = false;
        for (const auto& frame : frames) {
          const bool ok = Tool(frame, "Stylus").tool_to_tracker.ok();
          seen_ok = seen_ok || ok;
          if (seen_ok && !ok) ++not_ok_after_ok;
        }
        return not_ok_after_ok >= 10;
      },
      8.0);
  tracker.Stop();
  ASSERT_TRUE(enough);
  const Frames frames = log.frames();
  std::size_t first_disabled = frames.size();
  for (std::size_t k = 0; k < frames.size(); ++k) {
    if (!Tool(frames[k], "Stylus").tool_to_tracker.ok()) {
      first_disabled = k;
      break;
    }
  }
  ASSERT_GT(first_disabled, 0u);  // OK before the device disabled it
  ASSERT_LT(first_disabled + 1, frames.size());
  for (std::size_t k = first_disabled; k + 1 < frames.size(); ++k) {
    const NdiToolMeasurement& stylus = Tool(frames[k], "Stylus");
    // DISABLED maps to INVALID, and no earlier transform is carried over.
    EXPECT_EQ(stylus.tool_to_tracker.status, PoseStatus::kInvalid) << k;
    EXPECT_TRUE(stylus.tool_to_tracker.transform.isApprox(Rigid3::Identity())) << k;
    EXPECT_EQ(Tool(frames[k], "Reference").tool_to_tracker.status, PoseStatus::kOk) << k;
  }
  OSTNAV_LOG_INFO("measured: stylus OK for " << first_disabled << " frames, then "
                                             << frames.size() - 1 - first_disabled
                                             << " frames not OK (DISABLED)");
}

}  // namespace
}  // namespace ostnav::server
