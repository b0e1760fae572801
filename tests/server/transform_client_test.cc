// igtl::TransformClient (the client of the HMD and the tools) against the real IgtlServer over
// loopback: latest transforms with their status, commands answered by ID, and reconnection when
// the server restarts on the same port.
#include "igtl/transform_client.h"

#include "core/tcp.h"
#include "server/network/igtl_server.h"
#include "tests/server/igtl_server_test_support.h"

#include <gtest/gtest.h>

namespace ostnav::server {
namespace {

using test::LoopbackOptions;
using test::TestFrame;
using test::WaitUntil;

const std::vector<std::string> kNames = {"StylusTipToReference", "ReferenceToTracker",
                                         "HMDToReference"};

// Publishes frames (sequence from `first`) until `done` or 5 s; returns the last one published.
PublishedFrame PublishUntil(IgtlServer& server, std::uint64_t first,
                            const std::vector<std::string>& missing,
                            const std::function<bool()>& done) {
  PublishedFrame frame;
  const double deadline_s = NowSeconds() + 5.0;
  for (std::uint64_t s = first; NowSeconds() < deadline_s; ++s) {
    frame = TestFrame(s, kNames, missing);
    server.Publish(frame);
    if (WaitUntil(done, 0.01)) break;
  }
  return frame;
}

int FreePort() {
  TcpListener listener(0);
  return listener.port();
}

TEST(TransformClient, KeepsTheLatestTransformsWithStatusAndReconnectsAfterARestart) {
  IgtlServerHandlers handlers;
  handlers.command = [](const ClientInfo&, const igtl::Message&, const igtl::Command& command) {
    return "<Command><Result>true</Result><Message>" + command.name + "</Message></Command>";
  };
  auto server = std::make_unique<IgtlServer>(LoopbackOptions(), handlers);
  server->Start();
  const int port = server->port();

  igtl::TransformClient client({.host = "127.0.0.1", .port = port});
  ASSERT_TRUE(client.WaitConnected(5.0));
  // The client asked for version 2, so the MISSING HMD pose arrives, saying it is MISSING.
  const PublishedFrame frame = PublishUntil(*server, 1, {"HMDToReference"}, [&] {
    return client.Latest("HMDToReference") && client.Latest("StylusTipToReference");
  });
  const auto hmd = client.Latest("HMDToReference");
  ASSERT_TRUE(hmd);
  EXPECT_EQ(hmd->transform.status, PoseStatus::kMissing);
  EXPECT_EQ(client.Names(), (std::vector<std::string>{"HMDToReference", "ReferenceToTracker",
                                                      "StylusTipToReference"}));
  ASSERT_TRUE(client.LatestStatus());
  EXPECT_EQ(client.LatestStatus()->code, igtl::StatusCode::kOk);

  // After the last frame, the stylus holds that frame's value.
  ASSERT_TRUE(WaitUntil([&] {
    const auto stylus = client.Latest("StylusTipToReference");
    return stylus && stylus->transform.timestamp ==
                         WireTimestamp(frame.Find("StylusTipToReference")->pose.timestamp_s);
  }));
  const auto stylus = client.Latest("StylusTipToReference");
  EXPECT_EQ(stylus->transform.status, PoseStatus::kOk);
  EXPECT_TRUE(stylus->transform.from_to_to.isApprox(
      frame.Find("StylusTipToReference")->pose.transform.matrix(), 1e-4));
  EXPECT_GE(stylus->count, 1u);
  // An old value never reads as OK.
  EXPECT_EQ(stylus->StatusAt(stylus->received_s + 0.05, 0.1), PoseStatus::kOk);
  EXPECT_EQ(stylus->StatusAt(stylus->received_s + 0.2, 0.1), PoseStatus::kMissing);

  const auto reply = client.SendCommand({.id = 9, .name = "GetHealth", .text = "<Command/>"}, 5.0);
  ASSERT_TRUE(reply);
  EXPECT_EQ(reply->id, 9u);
  EXPECT_EQ(reply->text, "<Command><Result>true</Result><Message>GetHealth</Message></Command>");

  // The server goes away: the client notices, and the last values stay readable.
  server.reset();
  ASSERT_TRUE(WaitUntil([&] { return !client.connected(); }));
  EXPECT_TRUE(client.Latest("StylusTipToReference"));
  EXPECT_FALSE(client.SendCommand({.id = 10, .name = "GetHealth", .text = ""}, 0.2));

  // A new server on the same port: the client reconnects and gets its frames.
  IgtlServerOptions same_port = LoopbackOptions();
  same_port.config.port = port;
  server = std::make_unique<IgtlServer>(same_port, handlers);
  server->Start();
  ASSERT_TRUE(WaitUntil([&] { return client.connected() && client.connections() >= 2; }));
  const std::uint64_t count_before = client.Latest("StylusTipToReference")->count;
  const PublishedFrame after = PublishUntil(*server, 1000, {}, [&] {
    const auto hmd_now = client.Latest("HMDToReference");
    return hmd_now && hmd_now->transform.status == PoseStatus::kOk;
  });
  ASSERT_TRUE(WaitUntil([&] {
    const auto now = client.Latest("StylusTipToReference");
    return now->transform.timestamp ==
           WireTimestamp(after.Find("StylusTipToReference")->pose.timestamp_s);
  }));
  EXPECT_GT(client.Latest("StylusTipToReference")->count, count_before);
  EXPECT_TRUE(client.Latest("HMDToReference")
                  ->transform.from_to_to.isApprox(
                      after.Find("HMDToReference")->pose.transform.matrix(), 1e-4));
}

TEST(TransformClient, WithoutVersion2ItGetsOnlyTheOkTransforms) {
  IgtlServer server(LoopbackOptions(), {});
  server.Start();
  igtl::TransformClient client(
      {.host = "127.0.0.1", .port = server.port(), .request_header_version_2 = false});
  ASSERT_TRUE(client.WaitConnected(5.0));
  PublishUntil(server, 1, {"HMDToReference"},
               [&] { return client.Latest("ReferenceToTracker").has_value(); });
  // Version 1 cannot say MISSING, so the server leaves the HMD pose out.
  EXPECT_EQ(client.Names(),
            (std::vector<std::string>{"ReferenceToTracker", "StylusTipToReference"}));
  EXPECT_EQ(client.Latest("ReferenceToTracker")->transform.status, PoseStatus::kOk);
}

TEST(TransformClient, WithNoServerItIsNotConnectedAndSendsNothing) {
  igtl::TransformClient client({.host = "127.0.0.1", .port = FreePort()});
  EXPECT_FALSE(client.WaitConnected(0.3));
  EXPECT_FALSE(client.connected());
  EXPECT_EQ(client.connections(), 0u);
  EXPECT_FALSE(client.Send(igtl::MakeMessage("GET_STATUS", "")));
  EXPECT_FALSE(client.SendCommand({.id = 1, .name = "X", .text = ""}, 0.1));
  EXPECT_FALSE(client.Latest("StylusTipToReference"));
  client.Stop();
  client.Stop();
}

}  // namespace
}  // namespace ostnav::server
