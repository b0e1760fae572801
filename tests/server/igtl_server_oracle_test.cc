// The OpenIGTLink server read by an independent client: Debian's libopenigtlink 1.11 (protocol
// v2, test-only) connects with its own igtl::ClientSocket, unpacks our version-1 TRANSFORM, STATUS
// and STRING with its CRC check on, and finds the values we published.
#include "server/network/igtl_server.h"

#include "igtl/string_message.h"
#include "tests/server/igtl_server_test_support.h"

#include <gtest/gtest.h>
#include <igtlClientSocket.h>
#include <igtlMessageHeader.h>
#include <igtlStatusMessage.h>
#include <igtlStringMessage.h>
#include <igtlTransformMessage.h>

#include <string>

namespace ostnav::server {
namespace {

using test::LoopbackOptions;
using test::TestFrame;
using test::WaitUntil;

// Reads exactly `size` bytes. With a receive timeout set the library may return fewer per call
// (its readFully is ignored then), so this loops; each call waits at most the timeout.
bool ReceiveFully(::igtl::ClientSocket* socket, void* data, int size) {
  int got = 0;
  while (got < size) {
    const int n = socket->Receive(static_cast<char*>(data) + got, size - got);
    if (n <= 0) return false;  // error or timeout
    got += n;
  }
  return true;
}

// The next header from the socket.
::igtl::MessageHeader::Pointer ReceiveHeader(::igtl::ClientSocket* socket) {
  ::igtl::MessageHeader::Pointer header = ::igtl::MessageHeader::New();
  header->InitPack();
  if (!ReceiveFully(socket, header->GetPackPointer(), header->GetPackSize())) return nullptr;
  header->Unpack();
  return header;
}

// Receives the body into `message` and unpacks it with the CRC checked; true if that worked.
bool ReceiveBody(::igtl::ClientSocket* socket, const ::igtl::MessageHeader::Pointer& header,
                 ::igtl::MessageBase* message) {
  message->SetMessageHeader(header);
  message->AllocatePack();
  if (!ReceiveFully(socket, message->GetPackBodyPointer(), message->GetPackBodySize())) {
    return false;
  }
  return (message->Unpack(1) & ::igtl::MessageHeader::UNPACK_BODY) != 0;
}

TEST(IgtlServerOracle, LibOpenIgtLinkClientReadsOurTransformStatusAndString) {
  igtl::Status health;
  health.code = igtl::StatusCode::kOk;
  health.subcode = 12;
  health.error_name = "HEALTH";
  health.text = "tracker ok, 3 tools";
  IgtlServerHandlers handlers;
  handlers.status = [&] { return health; };
  IgtlServer server(LoopbackOptions(), handlers);
  server.Start();

  ::igtl::ClientSocket::Pointer socket = ::igtl::ClientSocket::New();
  ASSERT_EQ(socket->ConnectToServer("127.0.0.1", server.port()), 0);
  socket->SetReceiveTimeout(5000);  // ms
  ASSERT_TRUE(WaitUntil([&] { return server.connected_clients() == 1; }));

  // TRANSFORM
  const std::vector<std::string> names = {"StylusTipToReference", "ReferenceToTracker"};
  const PublishedFrame frame = TestFrame(3, names);
  server.Publish(frame);
  for (const std::string& name : names) {
    const ::igtl::MessageHeader::Pointer header = ReceiveHeader(socket);
    ASSERT_TRUE(header);
    EXPECT_STREQ(header->GetDeviceType(), "TRANSFORM");
    EXPECT_EQ(std::string(header->GetDeviceName()), name);
    ::igtl::TransformMessage::Pointer transform = ::igtl::TransformMessage::New();
    ASSERT_TRUE(ReceiveBody(socket, header, transform)) << "CRC or size rejected";
    ::igtl::Matrix4x4 m;
    transform->GetMatrix(m);
    const Eigen::Matrix4d expected = frame.Find(name)->pose.transform.matrix();
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) EXPECT_NEAR(m[r][c], expected(r, c), 1e-4) << r << "," << c;
    }
    unsigned int seconds = 0, fraction = 0;
    transform->GetTimeStamp(&seconds, &fraction);
    const std::uint64_t ours = WireTimestamp(frame.Find(name)->pose.timestamp_s);
    EXPECT_EQ(seconds, static_cast<unsigned int>(ours >> 32));
    // libopenigtlink round-trips the fraction through nanoseconds: within 2^-32 s * a few.
    EXPECT_NEAR(static_cast<double>(fraction), static_cast<double>(ours & 0xffffffffu), 8.0);
  }

  // STATUS, asked for with the library's own GET_STATUS.
  ::igtl::GetStatusMessage::Pointer get_status = ::igtl::GetStatusMessage::New();
  get_status->SetDeviceName("Oracle");
  get_status->Pack();
  ASSERT_EQ(socket->Send(get_status->GetPackPointer(), get_status->GetPackSize()), 1);
  {
    const ::igtl::MessageHeader::Pointer header = ReceiveHeader(socket);
    ASSERT_TRUE(header);
    EXPECT_STREQ(header->GetDeviceType(), "STATUS");
    ::igtl::StatusMessage::Pointer status = ::igtl::StatusMessage::New();
    ASSERT_TRUE(ReceiveBody(socket, header, status));
    EXPECT_EQ(status->GetCode(), 1);
    EXPECT_EQ(status->GetSubCode(), 12);
    EXPECT_STREQ(status->GetErrorName(), "HEALTH");
    EXPECT_STREQ(status->GetStatusString(), "tracker ok, 3 tools");
  }

  // STRING, broadcast by the server.
  server.Broadcast(igtl::MakeStringMessage("Server", {.bytes = "recording started"}));
  {
    const ::igtl::MessageHeader::Pointer header = ReceiveHeader(socket);
    ASSERT_TRUE(header);
    EXPECT_STREQ(header->GetDeviceType(), "STRING");
    ::igtl::StringMessage::Pointer text = ::igtl::StringMessage::New();
    ASSERT_TRUE(ReceiveBody(socket, header, text));
    EXPECT_STREQ(text->GetString(), "recording started");
    EXPECT_EQ(text->GetEncoding(), 3);
  }
  socket->CloseSocket();
  ASSERT_TRUE(WaitUntil([&] { return server.connected_clients() == 0; }));
  EXPECT_EQ(server.Clients().at(0).disconnect_reason, "closed by the client");
}

}  // namespace
}  // namespace ostnav::server
