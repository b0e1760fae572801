// TCP streams on loopback: connect, exchange, timeouts, and a peer that goes away.
#include "core/tcp.h"

#include <gtest/gtest.h>

#include <csignal>

namespace ostnav {
namespace {

class TcpTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { std::signal(SIGPIPE, SIG_IGN); }
};

TEST_F(TcpTest, ListenerBindsLoopbackByDefaultAndExchangesBytes) {
  TcpListener listener(0);
  EXPECT_EQ(listener.address(), "127.0.0.1");
  ASSERT_GT(listener.port(), 0);
  auto client = TcpConnect("127.0.0.1", listener.port(), 1.0);
  auto server_side = listener.Accept(1.0);
  ASSERT_NE(server_side, nullptr);

  client->Write("INIT:E3A5\r");
  std::string received;
  while (received.size() < 10) ASSERT_GT(server_side->Read(received, 64, 1.0), 0u);
  EXPECT_EQ(received, "INIT:E3A5\r");

  server_side->Write("OKAYA896\r");
  std::string reply;
  while (reply.size() < 9) ASSERT_GT(client->Read(reply, 64, 1.0), 0u);
  EXPECT_EQ(reply, "OKAYA896\r");
}

TEST_F(TcpTest, ReadTimesOutWithNothingToRead) {
  TcpListener listener(0);
  auto client = TcpConnect("127.0.0.1", listener.port(), 1.0);
  auto server_side = listener.Accept(1.0);
  std::string out;
  EXPECT_EQ(client->Read(out, 64, 0.02), 0u);
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(listener.Accept(0.01), nullptr);
}

TEST_F(TcpTest, PeerClosingIsReportedAsConnectionClosed) {
  TcpListener listener(0);
  auto client = TcpConnect("127.0.0.1", listener.port(), 1.0);
  auto server_side = listener.Accept(1.0);
  server_side.reset();
  std::string out;
  EXPECT_THROW(client->Read(out, 64, 1.0), ConnectionClosed);
  // Writing into a closed connection fails too (possibly only on the second write).
  EXPECT_THROW(
      {
        for (int i = 0; i < 100; ++i) client->Write(std::string(4096, 'x'));
      },
      IoError);
}

TEST_F(TcpTest, DiscardInputDropsWhatArrivedEarlier) {
  TcpListener listener(0);
  auto client = TcpConnect("127.0.0.1", listener.port(), 1.0);
  auto server_side = listener.Accept(1.0);
  server_side->Write("RESETBE6F\r");
  std::string peek;
  ASSERT_GT(client->Read(peek, 1, 1.0), 0u);  // wait until it has arrived
  client->DiscardInput();
  server_side->Write("OKAYA896\r");
  std::string out;
  while (out.size() < 9) ASSERT_GT(client->Read(out, 64, 1.0), 0u);
  EXPECT_EQ(out, "OKAYA896\r");
}

TEST_F(TcpTest, ConnectErrorsNameTheAddress) {
  int free_port;
  {
    TcpListener listener(0);
    free_port = listener.port();
  }
  try {
    TcpConnect("127.0.0.1", free_port, 0.5);
    FAIL() << "connected to a closed port";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("127.0.0.1:" + std::to_string(free_port)),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(TcpListener(0, "not-an-address"), IoError);
}

}  // namespace
}  // namespace ostnav
