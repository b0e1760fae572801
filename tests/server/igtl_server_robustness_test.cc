// The OpenIGTLink server under clients that misbehave: one that never reads while seven others
// take a 400 Hz stream, and clients that send garbage, a bad CRC, an absurd BODY_SIZE, an unknown
// type or hang up in the middle of a message. The misbehaving client is dropped with its reason;
// everyone else is served on.
#include "server/network/igtl_server.h"

#include "core/tcp.h"
#include "igtl/crc64.h"
#include "igtl/plus_transform.h"
#include "igtl/query_messages.h"
#include "igtl/string_message.h"
#include "tests/server/igtl_server_test_support.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <thread>

namespace ostnav::server {
namespace {

using test::CountersOf;
using test::LoopbackOptions;
using test::TestFrame;
using test::WaitUntil;

std::vector<std::string> ToolNames(int count) {
  std::vector<std::string> names;
  for (int i = 0; i < count; ++i) {
    std::string name = "Tool";
    name += std::to_string(i);
    name += "ToReference";
    names.push_back(name);
  }
  return names;
}

TEST(IgtlServerRobustness, SevenClientsGetEveryFrameWhileAStuckOneIsDropped) {
  constexpr int kReaders = 7;
  constexpr int kTools = 10;
  constexpr std::uint64_t kFrames = 800;  // 400 Hz for 2 s
  IgtlServerOptions options = LoopbackOptions();
  // Room (0.5 s of frames) for a reader that the loaded test machine stalls for a moment; the
  // stuck client fills its kernel buffers, then overflows its queue while the server waits 1 s
  // for it to accept a byte.
  options.client_queue_frames = 200;
  options.stuck_client_timeout_s = 1.0;
  IgtlServer server(options, {});
  server.Start();
  const std::vector<std::string> names = ToolNames(kTools);

  std::unique_ptr<FdStream> stuck = TcpConnect("127.0.0.1", server.port(), 2.0);  // never reads
  ASSERT_TRUE(WaitUntil([&] { return server.connected_clients() == 1; }));
  const std::uint64_t stuck_id = server.Clients().at(0).info.id;

  // Each reader checks that frame k's tool i arrives as the k-th message of tool i, in order.
  std::vector<std::atomic<std::uint64_t>> frames_complete(kReaders);
  std::vector<std::atomic<int>> errors(kReaders);
  std::vector<std::thread> readers;
  std::atomic<int> connected{0};
  for (int r = 0; r < kReaders; ++r) {
    readers.emplace_back([&, r] {
      try {
        igtl::Connection connection = igtl::Connection::Connect("127.0.0.1", server.port(), 2.0);
        ++connected;
        std::uint64_t expected_frame = 1;
        int expected_tool = 0;
        const double deadline_s = NowSeconds() + 30.0;
        while (expected_frame <= kFrames && NowSeconds() < deadline_s) {
          const auto message = connection.Receive(0.5);
          if (!message) continue;
          const igtl::ReceivedTransform t = igtl::ReadPlusTransformMessage(*message);
          const Rigid3 truth = test::TestPose(expected_tool, expected_frame);
          if (t.name != names[expected_tool] || !t.from_to_to.isApprox(truth.matrix(), 1e-4)) {
            ++errors[r];
          }
          if (++expected_tool == kTools) {
            expected_tool = 0;
            frames_complete[r] = expected_frame++;
          }
        }
      } catch (const std::exception& e) {
        ADD_FAILURE() << "reader " << r << ": " << e.what();
      }
    });
  }
  ASSERT_TRUE(WaitUntil([&] { return server.connected_clients() == kReaders + 1; }));

  double worst_publish_s = 0;
  const double start_s = NowSeconds();
  for (std::uint64_t s = 1; s <= kFrames; ++s) {
    const double due_s = start_s + static_cast<double>(s) / 400.0;
    while (NowSeconds() < due_s) std::this_thread::sleep_for(std::chrono::microseconds(200));
    const PublishedFrame frame = TestFrame(s, names);
    const double before_s = NowSeconds();
    server.Publish(frame);
    worst_publish_s = std::max(worst_publish_s, NowSeconds() - before_s);
  }
  for (std::thread& reader : readers) reader.join();

  for (int r = 0; r < kReaders; ++r) {
    EXPECT_EQ(frames_complete[r].load(), kFrames) << "reader " << r;
    EXPECT_EQ(errors[r].load(), 0) << "reader " << r;
  }
  ASSERT_TRUE(WaitUntil([&] { return !CountersOf(server, stuck_id).connected; }, 10.0));
  const ClientCounters counters = CountersOf(server, stuck_id);
  EXPECT_NE(counters.disconnect_reason.find("stuck"), std::string::npos)
      << counters.disconnect_reason;
  EXPECT_GT(counters.frames_dropped, 0u);
  EXPECT_LT(counters.frames_sent, kFrames);
  for (const ClientCounters& c : server.Clients()) {
    if (c.info.id != stuck_id) {
      EXPECT_EQ(c.frames_dropped, 0u) << "client " << c.info.id;
    }
  }
  // Reported, not asserted (tests never assert wall-clock time; bench/ measures it).
  ::testing::Test::RecordProperty("worst_publish_us", static_cast<int>(worst_publish_s * 1e6));
  std::printf("worst Publish: %.1f us over %llu frames\n", worst_publish_s * 1e6,
              static_cast<unsigned long long>(kFrames));
}

// Bytes that break the protocol, and what the server must say about them.
struct BadInput {
  const char* what;
  std::vector<std::uint8_t> bytes;
  bool hang_up_after;  // close the socket after sending
  const char* reason;  // expected in ClientCounters::disconnect_reason
};

std::vector<std::uint8_t> ValidString() {
  return igtl::Encode(igtl::MakeStringMessage("Client", {.bytes = "hello"}));
}

std::vector<BadInput> BadInputs() {
  std::vector<BadInput> cases;
  {
    std::vector<std::uint8_t> garbage(200);
    std::uint32_t x = 12345;  // a fixed linear congruential sequence: the same garbage every run
    for (auto& b : garbage) b = static_cast<std::uint8_t>((x = x * 1103515245u + 12345u) >> 24);
    garbage[0] = 0x7f;  // not version 1 or 2
    cases.push_back({"garbage", garbage, false, "not a header"});
  }
  {
    std::vector<std::uint8_t> bytes = ValidString();
    bytes.back() ^= 0x01;  // the body no longer matches its CRC
    cases.push_back({"bad CRC", bytes, false, "bad CRC"});
  }
  {
    std::vector<std::uint8_t> bytes = ValidString();
    for (int i = 0; i < 8; ++i) bytes[42 + i] = 0xff;  // BODY_SIZE (offset 42) = 2^64 - 1
    bytes.resize(igtl::kHeaderSize);
    cases.push_back({"huge BODY_SIZE", bytes, false, "body too large"});
  }
  {
    igtl::Message unknown = igtl::MakeMessage("NOT_A_TYPE", "Client");
    unknown.content = {1, 2, 3};
    cases.push_back({"unknown type", igtl::Encode(unknown), false, "unknown message type"});
  }
  {
    std::vector<std::uint8_t> bytes = ValidString();
    bytes.resize(bytes.size() - 3);
    cases.push_back({"hang-up mid-message", bytes, true, "middle of a message"});
  }
  {
    igtl::Message bad_query = igtl::MakeQueryMessage(igtl::kGetStatusType, "");
    bad_query.content = {0};  // GET_ requests have empty bodies
    cases.push_back({"GET_STATUS with a body", igtl::Encode(bad_query), false, "GET_STATUS"});
  }
  return cases;
}

TEST(IgtlServerRobustness, MalformedInputDropsThatClientAndOthersAreServedOn) {
  IgtlServerOptions options = LoopbackOptions();
  options.max_body_size = 1 << 20;
  IgtlServer server(options, {});
  server.Start();
  igtl::Connection good = igtl::Connection::Connect("127.0.0.1", server.port(), 2.0);
  ASSERT_TRUE(WaitUntil([&] { return server.connected_clients() == 1; }));
  const std::vector<std::string> names = {"StylusTipToReference"};
  std::uint64_t sequence = 0;

  for (const BadInput& bad : BadInputs()) {
    SCOPED_TRACE(bad.what);
    std::unique_ptr<FdStream> offender = TcpConnect("127.0.0.1", server.port(), 2.0);
    ASSERT_TRUE(WaitUntil([&] { return server.connected_clients() == 2; }));
    const std::uint64_t id = server.Clients().back().info.id;
    offender->Write(
        std::string_view(reinterpret_cast<const char*>(bad.bytes.data()), bad.bytes.size()));
    if (bad.hang_up_after) offender.reset();
    ASSERT_TRUE(WaitUntil([&] { return !CountersOf(server, id).connected; }));
    const std::string reason = CountersOf(server, id).disconnect_reason;
    EXPECT_NE(reason.find(bad.reason), std::string::npos) << reason;
    if (offender) {
      // The server closed its end.
      std::string bytes;
      EXPECT_THROW(
          {
            const double deadline_s = NowSeconds() + 5.0;
            while (NowSeconds() < deadline_s) offender->Read(bytes, 4096, 0.1);
          },
          ConnectionClosed);
    }
    // The well-behaved client still gets every frame.
    server.Publish(TestFrame(++sequence, names));
    const auto message = good.Receive(5.0);
    ASSERT_TRUE(message);
    EXPECT_EQ(igtl::ReadPlusTransformMessage(*message).name, names[0]);
    EXPECT_EQ(server.connected_clients(), 1u);
  }
  EXPECT_TRUE(server.Clients().front().connected);
}

}  // namespace
}  // namespace ostnav::server
