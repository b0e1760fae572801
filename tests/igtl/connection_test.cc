// igtl::Connection over a real loopback TCP socket: whole messages both ways whatever the chunking,
// a bounded wait when nothing comes, and errors that name the peer.
#include "igtl/connection.h"

#include "core/clock.h"
#include "core/tcp.h"
#include "igtl/string_message.h"
#include "igtl/transform_message.h"

#include <gtest/gtest.h>

#include <thread>

namespace ostnav::igtl {
namespace {

struct Pair {
  TcpListener listener{0};
  std::unique_ptr<FdStream> server_side;
  std::optional<Connection> client;

  Pair() {
    client.emplace(Connection::Connect("127.0.0.1", listener.port(), 2.0));
    server_side = listener.Accept(2.0);
  }
};

std::string AsString(const std::vector<std::uint8_t>& bytes) {
  return std::string(reinterpret_cast<const char*>(bytes.data()), bytes.size());
}

TEST(Connection, ReceivesWholeMessagesSentInAnyChunks) {
  Pair pair;
  ASSERT_TRUE(pair.server_side);
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m(0, 3) = 12.5;
  const Message first = MakeTransformMessage("StylusToTracker", m, 42);
  const Message second = MakeStringMessage("Server", {.bytes = "hello"}, 43, kHeaderVersion2);
  const std::string bytes = AsString(Encode(first)) + AsString(Encode(second));
  // Byte by byte for the first 70, then the rest at once.
  std::thread sender([&] {
    for (std::size_t i = 0; i < 70; ++i) pair.server_side->Write(bytes.substr(i, 1));
    pair.server_side->Write(bytes.substr(70));
  });
  const auto a = pair.client->Receive(5.0);
  const auto b = pair.client->Receive(5.0);
  sender.join();
  ASSERT_TRUE(a && b);
  EXPECT_EQ(*a, first);
  EXPECT_EQ(*b, second);
  EXPECT_FALSE(pair.client->Receive(0.02));
  EXPECT_EQ(pair.client->buffered_bytes(), 0u);
}

TEST(Connection, SendsWhatThePeerDecodes) {
  Pair pair;
  ASSERT_TRUE(pair.server_side);
  const Message message = MakeStringMessage("Client", {.bytes = "ping"});
  pair.client->Send(message);
  std::string received;
  const double deadline_s = NowSeconds() + 5.0;
  while (received.size() < Encode(message).size() && NowSeconds() < deadline_s) {
    pair.server_side->Read(received, 4096, 0.1);
  }
  EXPECT_EQ(received, AsString(Encode(message)));
}

TEST(Connection, PeerClosingIsConnectionClosedNamingThePeer) {
  Pair pair;
  ASSERT_TRUE(pair.server_side);
  const std::string bytes = AsString(Encode(MakeStringMessage("Server", {.bytes = "cut"})));
  pair.server_side->Write(bytes.substr(0, 20));  // part of a header, then gone
  pair.server_side.reset();
  try {
    const double deadline_s = NowSeconds() + 5.0;
    while (NowSeconds() < deadline_s) pair.client->Receive(0.1);
    FAIL() << "no ConnectionClosed";
  } catch (const ConnectionClosed& e) {
    EXPECT_NE(std::string(e.what()).find("127.0.0.1:"), std::string::npos) << e.what();
  }
  EXPECT_EQ(pair.client->buffered_bytes(), 20u);
}

TEST(Connection, BytesThatAreNotOpenIgtLinkAreAProtocolErrorNamingThePeer) {
  Pair pair;
  ASSERT_TRUE(pair.server_side);
  pair.server_side->Write(std::string(100, '\x7f'));
  try {
    pair.client->Receive(5.0);
    FAIL() << "no ProtocolError";
  } catch (const ProtocolError& e) {
    EXPECT_NE(std::string(e.what()).find("tcp 127.0.0.1:"), std::string::npos) << e.what();
  }
  EXPECT_THROW(pair.client->Receive(0.01), ProtocolError) << "and it stays failed";
}

TEST(Connection, ConnectingToNothingIsAnIoErrorNamingTheAddress) {
  int port = 0;
  {
    TcpListener listener(0);
    port = listener.port();
  }
  try {
    Connection::Connect("127.0.0.1", port, 1.0);
    FAIL() << "connected to nothing";
  } catch (const IoError& e) {
    std::string where = "127.0.0.1:";
    where += std::to_string(port);
    EXPECT_NE(std::string(e.what()).find(where), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ostnav::igtl
