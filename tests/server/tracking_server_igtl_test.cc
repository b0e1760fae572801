// The tracking server streaming over a real loopback socket: ostnav-server's wiring
// (tools/server_main.cc) of the TrackingServer's FrameBus to the OpenIGTLink server, with an
// OpenIGTLink client (igtl/transform_client.h) receiving what a 3D Slicer or an HMD would.
#include "server/tracking_server.h"

#include "tests/server/ndi_test_support.h"

#include "core/clock.h"
#include "core/device_set_config.h"
#include "core/logging.h"
#include "igtl/transform_client.h"
#include "server/network/igtl_server.h"
#include "sim/ndi_server.h"
#include "sim/scenario.h"

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>

namespace ostnav::server {
namespace {

namespace fs = std::filesystem;

TEST(TrackingServerOverIgtl, AClientReceivesEveryPublishedTransformWithItsStatus) {
  const sim::Scenario scenario = sim::DefaultScenario();
  sim::NdiServerOptions sim_options;
  sim_options.transport = sim::NdiTransport::kTcp;
  sim_options.port = 0;
  auto simulator = std::make_unique<sim::NdiServer>(scenario, sim_options);

  DeviceSetConfig config = LoadDeviceSetConfig(fs::path(OSTNAV_SOURCE_DIR) / "configs/demo.json");
  config.devices[0].ndi->simulate.reset();  // the simulator is in this process
  config.devices[0].ndi->tcp->port = simulator->port();
  config.server.port = 0;
  TrackingServerOptions options;
  options.devices.ndi.timing = FastTiming();
  TrackingServer tracking(config, options);

  IgtlServerOptions igtl_options;
  igtl_options.config = config.server;
  IgtlServerHandlers handlers;
  handlers.status = [&tracking] {
    igtl::Status status;
    status.text = tracking.HealthJson();
    return status;
  };
  handlers.command = [](const ClientInfo&, const igtl::Message&, const igtl::Command&) {
    return std::string("<Command><Result>false</Result></Command>");
  };
  IgtlServer igtl_server(igtl_options, handlers);
  igtl_server.Start();
  FrameBus::Subscription streaming = tracking.bus().Subscribe(
      [&igtl_server](const PublishedFrame& frame) { igtl_server.Publish(frame); });
  tracking.Start();

  igtl::TransformClientOptions client_options;
  client_options.port = igtl_server.port();
  igtl::TransformClient client(client_options);
  ASSERT_TRUE(client.WaitConnected(5.0));

  // Every published transform arrives, OK, with the value the bus published.
  for (const std::string& name : tracking.published_names()) {
    std::optional<igtl::LatestTransform> latest;
    for (int attempt = 0; attempt < 100; ++attempt) {
      latest = client.WaitForTransform(name, latest ? latest->count : 0, 2.0);
      if (latest && latest->transform.status == PoseStatus::kOk) break;
    }
    ASSERT_TRUE(latest) << name;
    EXPECT_EQ(latest->transform.status, PoseStatus::kOk) << name;
  }
  const auto tip = client.Latest("StylusTipToReference");
  ASSERT_TRUE(tip);
  const PublishedFrame last = tracking.bus().Last();
  ASSERT_NE(last.Find("StylusTipToReference"), nullptr);
  // The same pose within the head-like motion of a few frames (the bus moved on meanwhile).
  EXPECT_LT((tip->transform.from_to_to.block<3, 1>(0, 3) -
             last.Find("StylusTipToReference")->pose.transform.translation())
                .norm(),
            10.0);

  // Counting over 40 frames of the stream: the client gets the device's 20 Hz.
  const auto first = client.Latest("StylusToTracker");
  ASSERT_TRUE(first);
  auto later = client.WaitForTransform("StylusToTracker", first->count + 40, 10.0);
  ASSERT_TRUE(later);
  const double seconds =
      FromIgtlTimestamp(later->transform.timestamp) - FromIgtlTimestamp(first->transform.timestamp);
  const double rate_hz = static_cast<double>(later->count - first->count) / seconds;
  OSTNAV_LOG_INFO("measured: " << later->count - first->count << " StylusToTracker in " << seconds
                               << " s of message time: " << rate_hz << " Hz");
  EXPECT_NEAR(rate_hz, 20.0, 3.0);

  // The tracker goes away: the client is told MISSING, not left with an OK pose.
  simulator.reset();
  bool missing = false;
  for (int attempt = 0; attempt < 100 && !missing; ++attempt) {
    const auto now = client.Latest("StylusTipToReference");
    const auto next = client.WaitForTransform("StylusTipToReference", now ? now->count : 0, 1.0);
    missing = next && next->transform.status == PoseStatus::kMissing;
  }
  EXPECT_TRUE(missing);

  tracking.Stop();
  streaming.Reset();
  igtl_server.Stop();
  client.Stop();
}

}  // namespace
}  // namespace ostnav::server
