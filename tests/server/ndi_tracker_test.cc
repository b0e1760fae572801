// The NDI driver against the simulated tracker (sim/ndi_server.h) over a real pseudo-terminal and
// a real loopback TCP socket: bring-up with the two real .rom tools, tracking, missing and
// out-of-volume tools, fault injection, and a connection lost and restored.
#include "server/devices/ndi/ndi_tracker.h"

#include "tests/server/ndi_test_support.h"

#include "core/logging.h"
#include "core/tcp.h"
#include "server/devices/ndi/frame_clock.h"
#include "sim/ndi_device.h"
#include "sim/ndi_server.h"
#include "sim/pty.h"
#include "sim/scenario.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace ostnav::server {
namespace {

// Static tools facing the tracker (the .rom marker normals are the tool's +x; rotating by -90
// degrees about y turns them to the tracker's +z), well inside the volume: 0.9 m deep for a
// Vicra, 1.3 m for the pyramid volumes of Spectra and Vega (which start at 0.95 m).
std::string ScenarioJson(const std::string& tracker, const std::string& stylus_translation,
                         const std::string& stylus_extra, const std::string& faults) {
  std::string json = R"({"tracker": )";
  json += tracker;
  json += R"(, "seed": 11, "tools": [
      {"name": "Reference", "rom": "8700339.rom",
       "motion": {"type": "static", "pose": {"translation_mm": [-40, -30, )";
  json += tracker.find("vicra") != std::string::npos ? "-900" : "-1300";
  json += R"(], "rotation_vector_deg": [0, -90, 0]}}},
      {"name": "Stylus", "rom": "8700340.rom",
       "motion": {"type": "static", "pose": {"translation_mm": )";
  json += stylus_translation;
  json += R"(, "rotation_vector_deg": [0, -90, 0]}})";
  json += stylus_extra;
  json += "}]";
  if (!faults.empty()) {
    json += R"(, "faults": )";
    json += faults;
  }
  json += "}";
  return json;
}

sim::Scenario MakeScenario(const std::string& json) {
  return sim::ParseScenario(json, std::filesystem::path(OSTNAV_SOURCE_DIR) / "test.json");
}

NdiDeviceConfig SerialConfig(const std::string& path, NdiModel model = NdiModel::kVicra) {
  NdiDeviceConfig config;
  config.model = model;
  config.transport = NdiTransport::kSerial;
  NdiSerialConfig serial;
  serial.port = path;
  serial.baud = 115200;
  serial.hardware_handshake = false;
  config.serial = serial;
  return config;
}

NdiDeviceConfig TcpConfig(int port, NdiModel model) {
  NdiDeviceConfig config;
  config.model = model;
  config.transport = NdiTransport::kTcp;
  config.tcp = NdiTcpConfig{"127.0.0.1", port};
  return config;
}

// Every OK pose within the noise of the truth: 0.25 mm RMS per marker on a 4-marker tool gives
// well under 0.5 mm at the tool origin and a few tenths of a degree.
void ExpectOkPosesNearTruth(const Frames& frames, const sim::Scenario& scenario) {
  int ok = 0;
  double sum_squared_mm = 0, worst_deg = 0;
  for (const auto& frame : frames) {
    for (std::size_t i = 0; i < scenario.tools.size(); ++i) {
      const NdiToolMeasurement& m = Tool(frame, scenario.tools[i].name);
      if (!m.tool_to_tracker.ok()) continue;
      ++ok;
      const Rigid3 truth = scenario.ToolToTracker(i, 0.0);  // static scenario
      sum_squared_mm +=
          (m.tool_to_tracker.transform.translation() - truth.translation()).squaredNorm();
      worst_deg =
          std::max(worst_deg, DegreesFromRadians(RotationAngleBetween(
                                  m.tool_to_tracker.transform.rotation(), truth.rotation())));
      EXPECT_LT((m.tool_to_tracker.transform.translation() - truth.translation()).norm(), 1.0)
          << m.tool_name << " frame " << m.frame_number;
      EXPECT_LT(DegreesFromRadians(
                    RotationAngleBetween(m.tool_to_tracker.transform.rotation(), truth.rotation())),
                1.0)
          << m.tool_name;
      EXPECT_GT(m.rms_error_mm, 0.0);
      EXPECT_LT(m.rms_error_mm, 1.0);
      EXPECT_TRUE(m.port_status.ready());
    }
  }
  EXPECT_GT(ok, 0);
  OSTNAV_LOG_INFO("measured: " << ok << " OK poses, translation error RMS "
                               << std::sqrt(sum_squared_mm / std::max(ok, 1))
                               << " mm, worst rotation error " << worst_deg << " deg");
}

TEST(NdiTracker, BringsUpOverAPtyAndTracksBothRomToolsAtTheVicraRate) {
  const sim::Scenario scenario =
      MakeScenario(ScenarioJson(R"({"model": "vicra"})", "[60, 40, -950]", "", ""));
  sim::NdiServer server(scenario, sim::NdiServerOptions{});
  FrameLog log;
  NdiTracker tracker(SerialConfig(server.address()), RealTools(), log.Callback(), FastTiming());
  tracker.Start();
  ASSERT_TRUE(log.WaitFor(CountFrames(12), 5.0));
  EXPECT_TRUE(tracker.tracking());
  EXPECT_EQ(server.SlaveBaud(), 115200);  // COMM, then the host port switched
  tracker.Stop();

  const Frames frames = log.frames();
  ExpectOkPosesNearTruth({frames.begin(), frames.end() - 1}, scenario);
  // Vicra: 20 Hz measurements on a 60 Hz frame counter, so new frames are 3 counts apart.
  std::map<std::uint32_t, int> steps;
  for (std::size_t k = 1; k + 1 < frames.size(); ++k) {
    steps[Tool(frames[k], "Reference").frame_number -
          Tool(frames[k - 1], "Reference").frame_number]++;
  }
  EXPECT_GE(steps[3], static_cast<int>(frames.size()) - 4);
  // Frame times (from the frame numbers, FrameClock) advance with the frames.
  for (std::size_t k = 1; k + 1 < frames.size(); ++k) {
    EXPECT_GT(Tool(frames[k], "Reference").tool_to_tracker.timestamp_s,
              Tool(frames[k - 1], "Reference").tool_to_tracker.timestamp_s);
  }
  for (std::size_t k = 0; k + 1 < frames.size(); ++k) {
    EXPECT_EQ(Tool(frames[k], "Reference").tool_to_tracker.status, PoseStatus::kOk);
    EXPECT_EQ(Tool(frames[k], "Stylus").tool_to_tracker.status, PoseStatus::kOk);
  }
  // Stop delivers every tool MISSING: nothing stays OK after the driver stops measuring.
  for (const NdiToolMeasurement& m : frames.back()) {
    EXPECT_EQ(m.tool_to_tracker.status, PoseStatus::kMissing);
  }
  EXPECT_EQ(tracker.counters().link.bad_crc, 0u);
  EXPECT_GT(tracker.counters().link.replies, 20u);
}

TEST(NdiTracker, TracksAVegaOverTcpWithTextReplies) {
  const sim::Scenario scenario =
      MakeScenario(ScenarioJson(R"({"model": "vega"})", "[60, 40, -1200]", "", ""));
  sim::NdiServerOptions options;
  options.transport = sim::NdiTransport::kTcp;
  options.port = 0;
  sim::NdiServer server(scenario, options);
  NdiDeviceConfig config = TcpConfig(server.port(), NdiModel::kVega);
  config.reply_format = NdiReplyFormat::kTx;
  FrameLog log;
  NdiTracker tracker(config, RealTools(), log.Callback(), FastTiming());
  tracker.Start();
  ASSERT_TRUE(log.WaitFor(CountFrames(20), 5.0));
  tracker.Stop();
  const Frames frames = log.frames();
  ExpectOkPosesNearTruth({frames.begin(), frames.end() - 1}, scenario);
  for (std::size_t k = 0; k + 1 < frames.size(); ++k) {
    EXPECT_EQ(Tool(frames[k], "Reference").tool_to_tracker.status, PoseStatus::kOk);
    EXPECT_EQ(Tool(frames[k], "Stylus").tool_to_tracker.status, PoseStatus::kOk);
  }
  // A 60 Hz Vega on a 60 Hz counter: consecutive frames one count apart, most of the time.
  int one_apart = 0;
  for (std::size_t k = 1; k + 1 < frames.size(); ++k) {
    one_apart +=
        Tool(frames[k], "Stylus").frame_number - Tool(frames[k - 1], "Stylus").frame_number == 1;
  }
  EXPECT_GE(one_apart, static_cast<int>(frames.size()) / 2);
}

TEST(NdiTracker, AHiddenToolIsMissingAndOneBeyondTheVolumeIsOutOfVolume) {
  {
    const sim::Scenario scenario = MakeScenario(
        ScenarioJson(R"({"model": "vicra"})", "[60, 40, -950]", R"(, "dropouts": [[0, 100]])", ""));
    sim::NdiServer server(scenario, sim::NdiServerOptions{});
    FrameLog log;
    NdiTracker tracker(SerialConfig(server.address()), RealTools(), log.Callback(), FastTiming());
    tracker.Start();
    ASSERT_TRUE(log.WaitFor(CountFrames(6), 5.0));
    tracker.Stop();
    for (const auto& frame : log.frames()) {
      EXPECT_EQ(Tool(frame, "Stylus").tool_to_tracker.status, PoseStatus::kMissing);
    }
    EXPECT_EQ(Tool(log.frames()[2], "Reference").tool_to_tracker.status, PoseStatus::kOk);
  }
  {
    // 1.5 m deep: beyond the Vicra's back (about 1.34 m).
    const sim::Scenario scenario =
        MakeScenario(ScenarioJson(R"({"model": "vicra"})", "[0, 0, -1500]", "", ""));
    sim::NdiServer server(scenario, sim::NdiServerOptions{});
    FrameLog log;
    NdiTracker tracker(SerialConfig(server.address()), RealTools(), log.Callback(), FastTiming());
    tracker.Start();
    ASSERT_TRUE(log.WaitFor(CountFrames(6), 5.0));
    tracker.Stop();
    const Frames frames = log.frames();
    for (std::size_t k = 0; k + 1 < frames.size(); ++k) {
      EXPECT_EQ(Tool(frames[k], "Stylus").tool_to_tracker.status, PoseStatus::kOutOfVolume);
      EXPECT_TRUE(Tool(frames[k], "Stylus").port_status.out_of_volume());
      EXPECT_EQ(Tool(frames[k], "Reference").tool_to_tracker.status, PoseStatus::kOk);
    }
  }
}

TEST(NdiTracker, DropsAndCountsRepliesWithABadCrcOrCutShort) {
  const sim::Scenario scenario =
      MakeScenario(ScenarioJson(R"({"model": "spectra"})", "[60, 40, -1200]", "",
                                R"({"bad_crc_fraction": 0.25, "truncated_fraction": 0.1})"));
  sim::NdiServerOptions options;
  options.transport = sim::NdiTransport::kTcp;
  options.port = 0;
  sim::NdiServer server(scenario, options);
  FrameLog log;
  NdiTracker tracker(TcpConfig(server.port(), NdiModel::kSpectra), RealTools(), log.Callback(),
                     FastTiming());
  tracker.Start();
  ASSERT_TRUE(log.WaitFor(CountFrames(40), 8.0));
  tracker.Stop();
  EXPECT_GT(tracker.counters().link.bad_crc, 0u);
  EXPECT_GT(tracker.counters().link.truncated, 0u);
  EXPECT_GT(server.corrupted_replies(), 0);
  EXPECT_GT(tracker.counters().dropped_frames, 0u);  // the frames of the dropped replies
  OSTNAV_LOG_INFO("measured: " << tracker.counters().link.replies << " good replies, "
                               << tracker.counters().link.bad_crc << " bad CRC, "
                               << tracker.counters().link.truncated << " truncated, "
                               << tracker.counters().frames << " frames, "
                               << tracker.counters().dropped_frames << " dropped frames, "
                               << tracker.counters().losses << " losses");
  // No corrupted reply became a pose: every OK pose is within the noise of the truth.
  const Frames frames = log.frames();
  ExpectOkPosesNearTruth({frames.begin(), frames.end() - 1}, scenario);
}

// The connection closes at 1 s for 1 s: every tool MISSING at once, then OK again after the
// driver brought the device up again, and no OK pose in between.
void ExpectLossAndRecovery(const sim::Scenario& scenario, const NdiDeviceConfig& config,
                           sim::NdiServer& server) {
  FrameLog log;
  NdiTracker tracker(config, RealTools(), log.Callback(), FastTiming());
  tracker.Start();
  auto recovered = [](const Frames& frames) {
    bool lost = false;
    int ok_after = 0;
    for (const auto& frame : frames) {
      if (!lost) {
        lost = Tool(frame, "Reference").tool_to_tracker.status == PoseStatus::kMissing &&
               Tool(frame, "Stylus").tool_to_tracker.status == PoseStatus::kMissing;
      } else if (Tool(frame, "Reference").tool_to_tracker.ok()) {
        ++ok_after;
      }
    }
    return ok_after >= 5;
  };
  ASSERT_TRUE(log.WaitFor(recovered, 8.0)) << "frames: " << log.frames().size();
  tracker.Stop();
  EXPECT_GE(tracker.counters().losses, 1u);
  EXPECT_GE(tracker.counters().reconnects, 1u);
  EXPECT_GE(server.ScenarioTime(), 2.0);  // recovered only after the device came back

  // Between the all-MISSING frame and the first frame of the new session, nothing is OK.
  const Frames frames = log.frames();
  std::size_t loss = 0;
  while (loss < frames.size() &&
         Tool(frames[loss], "Reference").tool_to_tracker.status != PoseStatus::kMissing) {
    ++loss;
  }
  ASSERT_LT(loss, frames.size());
  ASSERT_GT(loss, 0u);  // tracked before the loss
  // Nothing stale: every OK pose after the loss is a new measurement, made after the device came
  // back at 2 s (the frame counter runs at 60 Hz from the simulator's start and INIT does not
  // reset it).
  for (std::size_t k = loss + 1; k < frames.size(); ++k) {
    for (const NdiToolMeasurement& m : frames[k]) {
      if (m.tool_to_tracker.ok()) {
        EXPECT_GE(m.frame_number, 2.0 * 60 - 1) << m.tool_name << " in frame " << k;
      }
    }
  }
  ExpectOkPosesNearTruth({frames.begin(), frames.end() - 1}, scenario);
}

TEST(NdiTracker, RecoversWhenTheTcpConnectionIsClosedMidStream) {
  const sim::Scenario scenario =
      MakeScenario(ScenarioJson(R"({"model": "vega"})", "[60, 40, -1200]", "",
                                R"({"close": {"at_s": 1.0, "seconds": 1.0}})"));
  sim::NdiServerOptions options;
  options.transport = sim::NdiTransport::kTcp;
  options.port = 0;
  sim::NdiServer server(scenario, options);
  ExpectLossAndRecovery(scenario, TcpConfig(server.port(), NdiModel::kVega), server);
  EXPECT_GE(server.clients_accepted(), 2);
}

TEST(NdiTracker, RecoversWhenThePtyGoesSilentMidStream) {
  const sim::Scenario scenario =
      MakeScenario(ScenarioJson(R"({"model": "vicra"})", "[60, 40, -950]", "",
                                R"({"close": {"at_s": 1.0, "seconds": 1.0}})"));
  sim::NdiServer server(scenario, sim::NdiServerOptions{});
  ExpectLossAndRecovery(scenario, SerialConfig(server.address()), server);
}

// A tracker left at another baud rate by an earlier session does not understand INIT; a serial
// break resets it to 9600 and it answers RESET. A pty carries no break, so this scripted front of
// the simulated device (sim::NdiDevice) plays the part: it ignores the first INIT and sends RESET
// a little after the driver gave up on it, then serves every command with the real device engine.
TEST(NdiTracker, SendsABreakWhenInitIsNotAnsweredAndBringsUpAfterReset) {
  const sim::Scenario scenario =
      MakeScenario(ScenarioJson(R"({"model": "vicra"})", "[60, 40, -950]", "", ""));
  sim::PseudoTerminal pty;
  std::atomic<bool> done{false};
  std::atomic<int> inits_ignored{0};
  std::thread device_thread([&] {
    sim::NdiDevice device(scenario);
    const auto start = std::chrono::steady_clock::now();
    auto now_s = [&] {
      return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    };
    std::string received;
    while (!done) {
      pty.master().Read(received, 4096, 0.05);
      std::size_t cr;
      while ((cr = received.find('\r')) != std::string::npos) {
        const std::string line = received.substr(0, cr + 1);
        received.erase(0, cr + 1);
        if (line.rfind("INIT", 0) == 0 && inits_ignored == 0) {
          ++inits_ignored;
          std::this_thread::sleep_for(std::chrono::milliseconds(700));  // driver times out at 0.5
          pty.master().Write("RESETBE6F\r");
          continue;
        }
        pty.master().Write(device.Handle(line, now_s()));
      }
    }
  });
  FrameLog log;
  NdiTracker tracker(SerialConfig(pty.slave_path()), RealTools(), log.Callback(), [] {
    NdiTrackerTiming timing = FastTiming();
    timing.reset_timeout_s = 1.0;
    return timing;
  }());
  tracker.Start();
  const bool tracked = log.WaitFor(CountFrames(5), 5.0);
  tracker.Stop();
  done = true;
  device_thread.join();
  ASSERT_TRUE(tracked);
  EXPECT_EQ(inits_ignored, 1);
  EXPECT_EQ(tracker.counters().bring_up_failures, 0u);  // recovered within the first bring-up
  EXPECT_EQ(Tool(log.frames()[2], "Stylus").tool_to_tracker.status, PoseStatus::kOk);
}

TEST(NdiTracker, RetriesWithBackoffWhileNoDeviceAnswers) {
  // A TCP port nobody listens on: bring-up fails, is retried, and Stop returns promptly.
  int free_port = 0;
  {
    TcpListener probe(0);
    free_port = probe.port();
  }
  FrameLog log;
  NdiTracker tracker(TcpConfig(free_port, NdiModel::kVega), RealTools(), log.Callback(),
                     FastTiming());
  tracker.Start();
  std::this_thread::sleep_for(std::chrono::milliseconds(600));
  tracker.Stop();
  EXPECT_GE(tracker.counters().bring_up_failures, 2u);
  EXPECT_FALSE(tracker.tracking());
  EXPECT_TRUE(log.frames().empty());
}

TEST(NdiTracker, RefusesAToolWhoseJsonGeometryCannotBeRead) {
  ToolConfig tool;
  tool.name = "Pointer";
  tool.geometry = "/nonexistent/pointer.json";
  try {
    NdiTracker::LoadTools({tool});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("Pointer"), std::string::npos);
  }
}

TEST(FrameClock, DatesFramesByTheirEarliestArrivalNotTheMeanOne) {
  // A Vicra measures at 20 Hz (frame counter 3 counts per frame at 60 Hz); the driver polls at
  // 24 Hz, so a frame waits 0-41.7 ms for the poll that fetches it, then 4 ms of transfer, then
  // 0-2 ms of scheduling. The least-squares line alone would date frames about 21 ms late.
  FrameClock clock;
  const double poll_period_s = 1.0 / 24.0, phase_s = 0.003;
  double worst_early = 0, worst_late = 0, mean_raw_delay = 0;
  int counted = 0;
  for (int k = 0; k < 400; ++k) {
    const double true_s = 10.0 + 0.05 * k;
    const double poll_s = phase_s + poll_period_s * std::ceil((true_s - phase_s) / poll_period_s);
    const double receive_s = poll_s + 0.004 + 0.002 * ((k * 7) % 10) / 10.0;
    const double filtered_s = clock.Add(static_cast<std::uint32_t>(1000 + 3 * k), receive_s);
    EXPECT_LE(filtered_s, receive_s + 1e-9) << "a frame dated after it arrived, frame " << k;
    if (k >= static_cast<int>(FrameClock::kWindow)) {
      const double error_s = filtered_s - (true_s + 0.004);  // the transfer cannot be seen
      worst_early = std::min(worst_early, error_s);
      worst_late = std::max(worst_late, error_s);
      mean_raw_delay += receive_s - true_s;
      ++counted;
    }
  }
  mean_raw_delay /= counted;
  EXPECT_GT(mean_raw_delay, 0.020);  // what the mean line would be off by
  // The phase left: the best of the 5 poll phases in a window is within 8.3 ms of no wait.
  EXPECT_GT(worst_early, -0.0005);
  EXPECT_LT(worst_late, 0.0085);
  EXPECT_EQ(clock.size(), FrameClock::kWindow);
  // The device was reset: the frame number goes back and the fit starts again.
  EXPECT_DOUBLE_EQ(clock.Add(0, 40.0), 40.0);
  EXPECT_EQ(clock.size(), 1u);
}

}  // namespace
}  // namespace ostnav::server
