// The simulated NDI tracker served over a real pseudo-terminal and a real TCP socket, talked to
// by a raw client written here with the ndi/ codec: bring-up, tracking replies, garbage,
// reconnects, the ground-truth file, and the stall and close faults.
#include "sim/ndi_server.h"

#include "core/clock.h"
#include "core/sequence_file.h"
#include "core/tcp.h"
#include "ndi/bx_reply.h"
#include "ndi/command.h"
#include "ndi/port_handle_replies.h"
#include "ndi/reply.h"
#include "ndi/rom_file.h"
#include "ndi/tx_reply.h"

#include <fcntl.h>
#include <termios.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <memory>

namespace ostnav::sim {
namespace {

using ndi::FormatCommand;

const std::string kOkay = "OKAYA896\r";

// Sends command lines and reads whole replies (ASCII through CR, BX by its header), each wait
// bounded by a timeout.
class RawClient {
 public:
  explicit RawClient(std::unique_ptr<FdStream> stream) : stream_(std::move(stream)) {}

  // The reply, or "" when none completed within timeout_s.
  std::string Exchange(const std::string& line, double timeout_s = 2.0) {
    stream_->Write(line);
    return ReadReply(timeout_s);
  }
  std::string ReadReply(double timeout_s) {
    const double deadline = NowSeconds() + timeout_s;
    while (true) {
      const auto length = ndi::CompleteReplyLength(
          {reinterpret_cast<const std::uint8_t*>(buffer_.data()), buffer_.size()});
      if (length.ok() && *length > 0) {
        std::string reply = buffer_.substr(0, *length);
        buffer_.erase(0, *length);
        return reply;
      }
      const double left = deadline - NowSeconds();
      if (left <= 0) return "";
      stream_->Read(buffer_, 4096, std::min(left, 0.05));
    }
  }
  FdStream& stream() { return *stream_; }

 private:
  std::unique_ptr<FdStream> stream_;
  std::string buffer_;
};

// Opens a pty slave as a serial driver would: raw, 9600 baud.
std::unique_ptr<FdStream> OpenSlave(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (fd < 0) throw IoError("cannot open " + path);
  termios tio{};
  ::tcgetattr(fd, &tio);
  ::cfmakeraw(&tio);
  ::cfsetspeed(&tio, B9600);
  ::tcsetattr(fd, TCSANOW, &tio);
  return std::make_unique<FdStream>(fd, "slave " + path);
}

void SetSlaveBaud(FdStream& stream, speed_t speed) {
  termios tio{};
  ::tcgetattr(stream.fd(), &tio);
  ::cfsetspeed(&tio, speed);
  ::tcsetattr(stream.fd(), TCSANOW, &tio);
}

// PHRQ, PVWR (only the chunks the file needs, as NDI's sample does), PINIT, PENA; the handle.
std::uint8_t LoadTool(RawClient& client, const std::string& part, char priority) {
  const auto handle =
      ndi::DecodePhrqReply(client.Exchange(FormatCommand("PHRQ", "*********1****")));
  EXPECT_TRUE(handle.ok());
  const std::vector<std::uint8_t> rom =
      ndi::LoadRomFile(NdiToolDefinitionsDir() / (part + ".rom")).bytes;
  for (const std::string& line : ndi::PvwrCommands(*handle, rom, ndi::CommandForm::kSpace)) {
    EXPECT_EQ(client.Exchange(line), kOkay);
  }
  const char hh[3] = {"0123456789ABCDEF"[*handle >> 4], "0123456789ABCDEF"[*handle & 15], 0};
  EXPECT_EQ(client.Exchange(FormatCommand("PINIT", hh)), kOkay);
  EXPECT_EQ(client.Exchange(FormatCommand("PENA", std::string(hh) + priority)), kOkay);
  return *handle;
}

std::span<const std::uint8_t> Bytes(const std::string& reply) {
  return {reinterpret_cast<const std::uint8_t*>(reply.data()), reply.size()};
}

TEST(NdiServer, ServesOverARealPtyAndSurvivesGarbageAndReconnects) {
  NdiServer server(DefaultScenario(), NdiServerOptions{});
  ASSERT_EQ(server.address().rfind("/dev/pts/", 0), 0u) << server.address();
  {
    RawClient client(OpenSlave(server.address()));
    EXPECT_EQ(client.Exchange("INIT:E3A5\r"), kOkay);
    EXPECT_EQ(client.Exchange(FormatCommand("COMM", "50000")), kOkay);
    SetSlaveBaud(client.stream(), B115200);  // as ndicapi does 100 ms after OKAY
    EXPECT_EQ(server.SlaveBaud(), 115200);
    EXPECT_EQ(server.comm().baud, 115200);
    // Garbage, then a too-long line without CR: errors, and the device keeps serving.
    EXPECT_EQ(client.Exchange(std::string("\x13\xfe garbage\r", 11)),
              ndi::FormatErrorReply(ndi::DeviceError::kInvalidCommand));
    EXPECT_EQ(client.Exchange(std::string(1500, 'Z')),
              ndi::FormatErrorReply(ndi::DeviceError::kCommandTooLong));
    EXPECT_EQ(client.Exchange("TX:0000\r"),
              ndi::FormatErrorReply(ndi::DeviceError::kBadCommandCrc));
    const std::uint8_t stylus = LoadTool(client, "8700340", 'D');
    EXPECT_EQ(client.Exchange("TSTART 80\r"), kOkay);
    const auto bx = ndi::DecodeBxReply(Bytes(client.Exchange(FormatCommand("BX", "0801"))));
    ASSERT_TRUE(bx.ok()) << bx.error().message;
    ASSERT_EQ(bx->handles.size(), 1u);
    EXPECT_EQ(bx->handles[0].handle, stylus);
    EXPECT_EQ(bx->handles[0].status, ndi::HandleStatus::kValid);
    EXPECT_EQ(client.Exchange("TSTOP \r"), kOkay);
  }  // the client closes the port
  RawClient again(OpenSlave(server.address()));
  EXPECT_EQ(again.Exchange("INIT \r"), kOkay);
  EXPECT_EQ(ndi::DecodePhsrReply(again.Exchange(FormatCommand("PHSR", "00")))->size(), 0u);
}

TEST(NdiServer, ServesOverTcpWithReconnectsAndWritesTheGroundTruth) {
  const std::filesystem::path truth =
      std::filesystem::temp_directory_path() / "ostnav_ndi_server_truth.igs.mha";
  std::filesystem::remove(truth);
  NdiServerOptions options;
  options.transport = NdiTransport::kTcp;
  options.port = 0;
  options.truth_path = truth;
  {
    NdiServer server(DefaultScenario(), options);
    ASSERT_GT(server.port(), 0);
    EXPECT_EQ(server.address(), "127.0.0.1:" + std::to_string(server.port()));
    {
      RawClient client(TcpConnect("127.0.0.1", server.port(), 2.0));
      EXPECT_EQ(client.Exchange("INIT\r"), kOkay);  // PLUS over the network: bare INIT
      const std::uint8_t reference = LoadTool(client, "8700339", 'S');
      const std::uint8_t stylus = LoadTool(client, "8700340", 'D');
      EXPECT_EQ(client.Exchange(FormatCommand("TSTART")), kOkay);
      const auto tx = ndi::DecodeTxReply(client.Exchange(FormatCommand("TX", "0801")));
      ASSERT_TRUE(tx.ok()) << tx.error().message;
      EXPECT_EQ(tx->Find(reference)->status, ndi::HandleStatus::kValid);
      EXPECT_EQ(tx->Find(stylus)->status, ndi::HandleStatus::kValid);
    }
    RawClient second(TcpConnect("127.0.0.1", server.port(), 2.0));
    EXPECT_EQ(second.Exchange(FormatCommand("INIT")), kOkay);
    EXPECT_EQ(server.clients_accepted(), 2);
    // Let at least a few measurements pass (bounded: the reply is immediate).
    while (server.ScenarioTime() < 0.3) second.Exchange(FormatCommand("BEEP", "1"));
  }  // the server stops and flushes the truth
  const Sequence sequence = ReadSequenceFile(truth);
  ASSERT_GE(sequence.frames.size(), 6u);  // 0.3 s at 20 Hz
  EXPECT_EQ(sequence.frames[1].frame_number, 3);
  EXPECT_TRUE(sequence.OkTransform(0, "ReferenceToTracker").has_value());
  EXPECT_TRUE(sequence.OkTransform(0, "StylusToTracker").has_value());
  std::filesystem::remove(truth);
}

TEST(NdiServer, ClosesTheTcpConnectionAtTheScriptedTimeAndAcceptsAgainAfter) {
  Scenario scenario = DefaultScenario();
  scenario.faults.close = TimeInterval{0.3, 0.8};
  NdiServerOptions options;
  options.transport = NdiTransport::kTcp;
  options.port = 0;
  NdiServer server(std::move(scenario), options);
  RawClient client(TcpConnect("127.0.0.1", server.port(), 2.0));
  EXPECT_EQ(client.Exchange("INIT\r"), kOkay);
  bool closed = false;
  while (!closed && server.ScenarioTime() < 3.0) {  // the close is due at 0.3 s
    try {
      client.Exchange(FormatCommand("BEEP", "1"), 0.05);
    } catch (const ConnectionClosed&) {
      closed = true;
    } catch (const IoError&) {
      closed = true;  // a reset is a close too
    }
  }
  EXPECT_TRUE(closed);
  // While the device is away, a new connection is dropped at once.
  while (server.ScenarioTime() < 0.9) {
    RawClient early(TcpConnect("127.0.0.1", server.port(), 2.0));
    try {
      early.Exchange("INIT\r", 0.05);
    } catch (const IoError&) {
    }
  }
  RawClient back(TcpConnect("127.0.0.1", server.port(), 2.0));
  EXPECT_EQ(back.Exchange("INIT\r"), kOkay);
}

TEST(NdiServer, AStallDelaysRepliesWithoutLosingThem) {
  Scenario scenario = DefaultScenario();
  scenario.faults.stall = TimeInterval{0.0, 1.5};
  NdiServer server(std::move(scenario), NdiServerOptions{});
  RawClient client(OpenSlave(server.address()));
  EXPECT_EQ(client.Exchange("INIT\r", 0.3), "");  // nothing while stalled
  EXPECT_EQ(client.ReadReply(3.0), kOkay);        // then the queued command is answered
  EXPECT_EQ(client.Exchange("INIT\r"), kOkay);
}

}  // namespace
}  // namespace ostnav::sim
