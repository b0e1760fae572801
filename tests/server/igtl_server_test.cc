// The OpenIGTLink server over real loopback sockets: what clients receive (names, statuses,
// values, timestamps, header versions), the queries and commands it answers, and who may connect.
#include "server/network/igtl_server.h"

#include "core/tcp.h"
#include "igtl/command_message.h"
#include "igtl/plus_transform.h"
#include "igtl/query_messages.h"
#include "igtl/status_message.h"
#include "igtl/string_message.h"
#include "igtl/tracking_data_message.h"
#include "igtl/transform_message.h"
#include "tests/server/igtl_server_test_support.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <mutex>

namespace ostnav::server {
namespace {

using test::CountersOf;
using test::LoopbackOptions;
using test::ReceiveType;
using test::TestFrame;
using test::WaitUntil;

constexpr double kMatrixTolerance = 1e-4;  // mm (and unitless rotation): float32 on the wire

const std::vector<std::string> kNames = {"StylusTipToReference", "ReferenceToTracker",
                                         "HMDToReference"};

igtl::Connection ConnectTo(const IgtlServer& server) {
  return igtl::Connection::Connect("127.0.0.1", server.port(), 2.0);
}

// Connects and waits until the server has a session for it (frames published before that are
// not for this client).
igtl::Connection ConnectAndWait(const IgtlServer& server, std::size_t clients_then = 1) {
  igtl::Connection connection = ConnectTo(server);
  EXPECT_TRUE(WaitUntil([&] { return server.connected_clients() >= clients_then; }));
  return connection;
}

void ExpectTransformMatches(const igtl::Message& message, const PublishedTransform& expected) {
  const igtl::ReceivedTransform received = igtl::ReadPlusTransformMessage(message);
  EXPECT_EQ(received.name, expected.name);
  EXPECT_EQ(message.device_name, expected.name.substr(0, igtl::kDeviceNameSize));
  EXPECT_TRUE(received.from_to_to.isApprox(expected.pose.transform.matrix(), kMatrixTolerance))
      << received.from_to_to << "\nvs\n"
      << expected.pose.transform.matrix();
  EXPECT_EQ(message.timestamp, WireTimestamp(expected.pose.timestamp_s));
}

TEST(IgtlServer, PublishedFramesReachAVersion1ClientWithOnlyTheOkTransforms) {
  IgtlServer server(LoopbackOptions(), {});
  server.Start();
  igtl::Connection client = ConnectAndWait(server);

  std::vector<PublishedFrame> frames;
  for (std::uint64_t s = 1; s <= 5; ++s) {
    frames.push_back(TestFrame(s, kNames, {"HMDToReference"}));
    server.Publish(frames.back());
  }
  // Version 1 cannot carry a status: the MISSING HMD pose is left out, the OK ones come in order.
  for (const PublishedFrame& frame : frames) {
    for (const std::string& name : {kNames[0], kNames[1]}) {
      const auto message = client.Receive(5.0);
      ASSERT_TRUE(message);
      EXPECT_EQ(message->type, "TRANSFORM");
      EXPECT_EQ(message->header_version, igtl::kHeaderVersion1);
      EXPECT_TRUE(message->metadata.empty());
      ExpectTransformMatches(*message, *frame.Find(name));
    }
  }
  EXPECT_FALSE(client.Receive(0.05)) << "nothing else was published";
  const ClientCounters counters = server.Clients().at(0);
  EXPECT_EQ(counters.info.address, "127.0.0.1");
  EXPECT_EQ(counters.info.header_version, igtl::kHeaderVersion1);
  EXPECT_EQ(counters.frames_sent, 5u);
  EXPECT_EQ(counters.frames_dropped, 0u);
}

TEST(IgtlServer, ClientGetsVersion2WithStatusMetadataAfterItSendsVersion2) {
  IgtlServer server(LoopbackOptions(), {});
  server.Start();
  igtl::Connection client = ConnectAndWait(server);
  const std::vector<std::string> names = {"StylusTipToReference", "HMDToReference",
                                          "LongToolNameTipToReference"};  // 26 characters

  server.Publish(TestFrame(1, names, {"HMDToReference"}));
  auto before = client.Receive(5.0);
  ASSERT_TRUE(before);
  EXPECT_EQ(before->header_version, igtl::kHeaderVersion1);

  client.Send(igtl::MakeQueryMessage(igtl::kGetStatusType, "", 0, igtl::kHeaderVersion2));
  const auto status = ReceiveType(client, igtl::kStatusType);
  ASSERT_TRUE(status);
  EXPECT_EQ(status->header_version, igtl::kHeaderVersion2);
  EXPECT_EQ(igtl::ReadStatusMessage(*status).code, igtl::StatusCode::kOk);

  const PublishedFrame frame = TestFrame(2, names, {"HMDToReference"});
  server.Publish(frame);
  for (const PublishedTransform& expected : frame.transforms) {
    const auto message = ReceiveType(client, igtl::kTransformType);
    ASSERT_TRUE(message);
    EXPECT_EQ(message->header_version, igtl::kHeaderVersion2);
    ExpectTransformMatches(*message, expected);
    const igtl::ReceivedTransform received = igtl::ReadPlusTransformMessage(*message);
    EXPECT_EQ(received.status, expected.pose.status) << expected.name;
    ASSERT_NE(message->metadata.Find("TransformStatus"), nullptr);
    EXPECT_EQ(message->metadata.Find("TransformStatus")->value, ToString(expected.pose.status));
    EXPECT_EQ(message->metadata.Find("TransformValid")->value,
              expected.pose.ok() ? "true" : "false");
    EXPECT_EQ(message->metadata.Find("IGTL_DEVICE_NAME")->value, expected.name);
  }
  EXPECT_EQ(server.Clients().at(0).info.header_version, igtl::kHeaderVersion2);
}

TEST(IgtlServer, ConfiguredHeaderVersionIsForcedWhateverTheClientSpeaks) {
  for (const auto& [mode, expected] : {std::pair{IgtlHeaderVersion::kV1, igtl::kHeaderVersion1},
                                       std::pair{IgtlHeaderVersion::kV2, igtl::kHeaderVersion2}}) {
    IgtlServerOptions options = LoopbackOptions();
    options.config.header_version = mode;
    IgtlServer server(options, {});
    server.Start();
    igtl::Connection client = ConnectAndWait(server);
    client.Send(igtl::MakeQueryMessage(igtl::kGetStatusType, "", 0, igtl::kHeaderVersion2));
    const auto status = ReceiveType(client, igtl::kStatusType);
    ASSERT_TRUE(status);
    EXPECT_EQ(status->header_version, expected);
    server.Publish(TestFrame(1, kNames));
    const auto transform = ReceiveType(client, igtl::kTransformType);
    ASSERT_TRUE(transform);
    EXPECT_EQ(transform->header_version, expected);
    EXPECT_EQ(transform->metadata.empty(), expected == igtl::kHeaderVersion1);
  }
}

TEST(IgtlServer, AnswersGetTransformWithTheLatestValues) {
  IgtlServer server(LoopbackOptions(), {});
  server.Start();
  igtl::Connection client = ConnectAndWait(server);
  server.Publish(TestFrame(1, kNames));
  const PublishedFrame latest = TestFrame(2, kNames, {"HMDToReference"});
  server.Publish(latest);
  // Let the streamed frames arrive first, so the replies are the next messages.
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(client.Receive(5.0));

  client.Send(igtl::MakeQueryMessage(igtl::kGetTransformType, "ReferenceToTracker"));
  auto reply = client.Receive(5.0);
  ASSERT_TRUE(reply);
  ExpectTransformMatches(*reply, *latest.Find("ReferenceToTracker"));

  // Every one (version 1: every OK one).
  client.Send(igtl::MakeQueryMessage(igtl::kGetTransformType, ""));
  for (const std::string& name : {kNames[0], kNames[1]}) {
    reply = client.Receive(5.0);
    ASSERT_TRUE(reply);
    ExpectTransformMatches(*reply, *latest.Find(name));
  }

  // A MISSING one cannot be said in a version-1 TRANSFORM: a STATUS says so instead.
  client.Send(igtl::MakeQueryMessage(igtl::kGetTransformType, "HMDToReference"));
  reply = client.Receive(5.0);
  ASSERT_TRUE(reply);
  ASSERT_EQ(reply->type, "STATUS");
  EXPECT_EQ(igtl::ReadStatusMessage(*reply).code, igtl::StatusCode::kNotReady);
  EXPECT_NE(igtl::ReadStatusMessage(*reply).text.find("MISSING"), std::string::npos);

  client.Send(igtl::MakeQueryMessage(igtl::kGetTransformType, "NoSuchToReference"));
  reply = client.Receive(5.0);
  ASSERT_TRUE(reply);
  ASSERT_EQ(reply->type, "STATUS");
  EXPECT_EQ(igtl::ReadStatusMessage(*reply).code, igtl::StatusCode::kNotFound);
  EXPECT_TRUE(server.Clients().at(0).connected);
}

TEST(IgtlServer, AnswersGetStatusFromTheHandler) {
  IgtlServerHandlers handlers;
  igtl::Status health;
  health.code = igtl::StatusCode::kNotReady;
  health.subcode = 3;
  health.error_name = "TRACKER";
  health.text = "ndi: reconnecting";
  handlers.status = [&] { return health; };
  IgtlServer server(LoopbackOptions(), handlers);
  server.Start();
  igtl::Connection client = ConnectAndWait(server);
  client.Send(igtl::MakeQueryMessage(igtl::kGetStatusType, "Server"));
  const auto reply = ReceiveType(client, igtl::kStatusType);
  ASSERT_TRUE(reply);
  EXPECT_EQ(reply->device_name, "Server");
  EXPECT_EQ(igtl::ReadStatusMessage(*reply), health);
}

TEST(IgtlServer, StreamsTrackingDataAtTheRequestedResolutionUntilStopped) {
  IgtlServer server(LoopbackOptions(), {});
  server.Start();
  igtl::Connection client = ConnectAndWait(server);
  client.Send(igtl::MakeStartTrackingDataMessage("", {.resolution_ms = 10, .coordinate_name = ""}));
  const auto started = ReceiveType(client, igtl::kRtsTrackingDataType);
  ASSERT_TRUE(started);
  EXPECT_EQ(igtl::ReadRtsTrackingDataMessage(*started), igtl::kRtsSuccess);

  // Frames 2.5 ms apart with a 10 ms resolution: frames 0, 4, 8, ... carry TDATA.
  std::vector<PublishedFrame> frames;
  for (std::uint64_t s = 0; s < 12; ++s) {
    frames.push_back(TestFrame(s, kNames, {"HMDToReference"}));
    server.Publish(frames.back());
  }
  std::vector<std::vector<igtl::TrackingDataElement>> received;
  for (int i = 0; i < 12 * 2 + 3; ++i) {  // 2 TRANSFORMs per frame, 3 TDATA
    const auto message = client.Receive(5.0);
    ASSERT_TRUE(message);
    if (message->type == "TDATA") {
      EXPECT_EQ(message->device_name, "TDATA_2Elem");  // the MISSING tool is left out
      received.push_back(igtl::ReadTrackingDataMessage(*message));
    }
  }
  ASSERT_EQ(received.size(), 3u);
  for (std::size_t k = 0; k < received.size(); ++k) {
    const PublishedFrame& frame = frames[4 * k];
    ASSERT_EQ(received[k].size(), 2u);
    for (std::size_t e = 0; e < 2; ++e) {
      EXPECT_EQ(received[k][e].name, kNames[e]);
      EXPECT_EQ(received[k][e].type, igtl::TrackingElementType::k6D);
      EXPECT_TRUE(received[k][e].tool_to_reference.isApprox(
          frame.Find(kNames[e])->pose.transform.matrix(), kMatrixTolerance));
    }
  }

  client.Send(igtl::MakeStopTrackingDataMessage(""));
  const auto stopped = ReceiveType(client, igtl::kRtsTrackingDataType);
  ASSERT_TRUE(stopped);
  EXPECT_EQ(igtl::ReadRtsTrackingDataMessage(*stopped), igtl::kRtsSuccess);
  for (std::uint64_t s = 12; s < 20; ++s) server.Publish(TestFrame(s, kNames));
  for (int i = 0; i < 8 * 3; ++i) {
    const auto message = client.Receive(5.0);
    ASSERT_TRUE(message);
    EXPECT_EQ(message->type, "TRANSFORM") << "no TDATA after STP_TDATA";
  }
}

TEST(IgtlServer, CommandGoesToTheHandlerAndItsReplyBackWithTheSameId) {
  std::mutex mutex;
  std::vector<std::string> seen;
  IgtlServerHandlers handlers;
  handlers.command = [&](const ClientInfo& client, const igtl::Message& message,
                         const igtl::Command& command) -> std::string {
    if (command.name == "Fail") throw std::runtime_error("capture <pivot> is not running");
    std::lock_guard lock(mutex);
    seen.push_back(command.name + " " + command.text + " v" +
                   std::to_string(client.header_version) + " " + message.device_name);
    return "<Command><Result>true</Result></Command>";
  };
  IgtlServer server(LoopbackOptions(), handlers);
  server.Start();
  igtl::Connection client = ConnectAndWait(server);
  client.Send(igtl::MakeCommandMessage(
      "CMD_42",
      {.id = 42, .name = "StartRecording", .text = "<Command Name=\"StartRecording\"/>"}));
  auto reply = ReceiveType(client, igtl::kCommandReplyType);
  ASSERT_TRUE(reply);
  igtl::Command answer = igtl::ReadCommandReplyMessage(*reply);
  EXPECT_EQ(answer.id, 42u);
  EXPECT_EQ(answer.name, "StartRecording");
  EXPECT_EQ(answer.text, "<Command><Result>true</Result></Command>");
  EXPECT_EQ(reply->header_version, igtl::kHeaderVersion2);  // the client spoke version 2
  {
    std::lock_guard lock(mutex);
    ASSERT_EQ(seen.size(), 1u);
    EXPECT_EQ(seen[0], "StartRecording <Command Name=\"StartRecording\"/> v2 CMD_42");
  }

  // A handler that throws: an error reply with its reason (XML-escaped), the client stays.
  client.Send(igtl::MakeCommandMessage("CMD_43", {.id = 43, .name = "Fail", .text = ""}));
  reply = ReceiveType(client, igtl::kCommandReplyType);
  ASSERT_TRUE(reply);
  answer = igtl::ReadCommandReplyMessage(*reply);
  EXPECT_EQ(answer.id, 43u);
  EXPECT_NE(answer.text.find("<Result>false</Result>"), std::string::npos) << answer.text;
  EXPECT_NE(answer.text.find("capture &lt;pivot&gt; is not running"), std::string::npos);
  EXPECT_TRUE(server.Clients().at(0).connected);
}

TEST(IgtlServer, CommandWithoutAHandlerGetsAnErrorReply) {
  IgtlServer server(LoopbackOptions(), {});
  server.Start();
  igtl::Connection client = ConnectAndWait(server);
  client.Send(igtl::MakeCommandMessage("", {.id = 7, .name = "SaveCalibration", .text = "x"}));
  const auto reply = ReceiveType(client, igtl::kCommandReplyType);
  ASSERT_TRUE(reply);
  const igtl::Command answer = igtl::ReadCommandReplyMessage(*reply);
  EXPECT_EQ(answer.id, 7u);
  EXPECT_EQ(answer.name, "SaveCalibration");
  EXPECT_NE(answer.text.find("<Result>false</Result>"), std::string::npos) << answer.text;
}

TEST(IgtlServer, BroadcastReachesEveryClientInItsHeaderVersion) {
  IgtlServer server(LoopbackOptions(), {});
  server.Start();
  igtl::Connection v1 = ConnectAndWait(server, 1);
  igtl::Connection v2 = ConnectAndWait(server, 2);
  v2.Send(igtl::MakeQueryMessage(igtl::kGetStatusType, "", 0, igtl::kHeaderVersion2));
  ASSERT_TRUE(ReceiveType(v2, igtl::kStatusType));
  igtl::Message notice =
      igtl::MakeStringMessage("Server", {.bytes = "recording started"}, 0, igtl::kHeaderVersion2);
  notice.metadata.Set("Kind", "notice");
  server.Broadcast(notice);
  const auto at_v1 = ReceiveType(v1, igtl::kStringType);
  const auto at_v2 = ReceiveType(v2, igtl::kStringType);
  ASSERT_TRUE(at_v1 && at_v2);
  EXPECT_EQ(igtl::ReadStringMessage(*at_v1).bytes, "recording started");
  EXPECT_EQ(at_v1->header_version, igtl::kHeaderVersion1);
  EXPECT_TRUE(at_v1->metadata.empty());
  EXPECT_EQ(igtl::ReadStringMessage(*at_v2).bytes, "recording started");
  EXPECT_EQ(at_v2->header_version, igtl::kHeaderVersion2);
  ASSERT_NE(at_v2->metadata.Find("Kind"), nullptr);
}

// A loopback connection from a chosen source address (Linux routes all of 127.0.0.0/8 to lo).
int ConnectFrom(const std::string& source, int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in local{};
  local.sin_family = AF_INET;
  ::inet_pton(AF_INET, source.c_str(), &local.sin_addr);
  EXPECT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&local), sizeof(local)), 0);
  sockaddr_in remote{};
  remote.sin_family = AF_INET;
  remote.sin_port = htons(static_cast<std::uint16_t>(port));
  ::inet_pton(AF_INET, "127.0.0.1", &remote.sin_addr);
  EXPECT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&remote), sizeof(remote)), 0);
  return fd;
}

TEST(IgtlServer, RefusesAddressesNotOnTheAllowList) {
  IgtlServerOptions options = LoopbackOptions();
  options.config.allow = {"127.0.0.2"};
  IgtlServer server(options, {});
  server.Start();

  // From 127.0.0.1: closed at once, counted, no session.
  std::unique_ptr<FdStream> refused = TcpConnect("127.0.0.1", server.port(), 2.0);
  std::string bytes;
  EXPECT_THROW(
      {
        const double deadline_s = NowSeconds() + 5.0;
        while (NowSeconds() < deadline_s) refused->Read(bytes, 100, 0.1);
      },
      ConnectionClosed);
  EXPECT_EQ(server.refused_connections(), 1u);
  EXPECT_TRUE(server.Clients().empty());

  // From 127.0.0.2: served.
  FdStream allowed(ConnectFrom("127.0.0.2", server.port()), "from 127.0.0.2");
  ASSERT_TRUE(WaitUntil([&] { return server.connected_clients() == 1; }));
  EXPECT_EQ(server.Clients().at(0).info.address, "127.0.0.2");
  EXPECT_EQ(server.refused_connections(), 1u);
}

TEST(IgtlServer, StopDisconnectsEveryClientAndFreesThePort) {
  auto server = std::make_unique<IgtlServer>(LoopbackOptions(), IgtlServerHandlers{});
  server->Start();
  const int port = server->port();
  igtl::Connection client = ConnectAndWait(*server);
  server->Stop();
  server->Stop();  // twice is fine
  EXPECT_THROW(
      {
        const double deadline_s = NowSeconds() + 5.0;
        while (NowSeconds() < deadline_s) client.Receive(0.1);
      },
      ConnectionClosed);
  const ClientCounters counters = server->Clients().at(0);
  EXPECT_FALSE(counters.connected);
  EXPECT_EQ(counters.disconnect_reason, "server stopping");
  server.reset();
  IgtlServerOptions same_port = LoopbackOptions();
  same_port.config.port = port;
  EXPECT_NO_THROW(IgtlServer again(same_port, {}));
}

}  // namespace
}  // namespace ostnav::server
