// The serial port talking to a pseudo-terminal, as the NDI driver talks to the simulator.
#include "server/devices/ndi/serial_port.h"
#include "server/devices/ndi/usb_discovery.h"
#include "sim/pty.h"

#include <gtest/gtest.h>

namespace ostnav::server {
namespace {

std::string ReadAtLeast(ByteStream& stream, std::size_t n) {
  std::string out;
  while (out.size() < n) {
    if (stream.Read(out, 256, 1.0) == 0) break;
  }
  return out;
}

TEST(SerialPort, ExchangesBytesWithThePtyMasterUnchanged) {
  sim::PseudoTerminal pty;
  auto port = SerialPort::Open(pty.slave_path());
  EXPECT_EQ(port->baud(), 9600);
  // Every byte value passes untouched (BX replies are binary; CR must not become LF).
  std::string all;
  for (int i = 0; i < 256; ++i) all.push_back(static_cast<char>(i));
  port->Write(all);
  EXPECT_EQ(ReadAtLeast(pty.master(), all.size()), all);
  pty.master().Write("OKAYA896\r");
  EXPECT_EQ(ReadAtLeast(*port, 9), "OKAYA896\r");
}

TEST(SerialPort, BaudChangesAreVisibleToTheDevice) {
  sim::PseudoTerminal pty;
  auto port = SerialPort::Open(pty.slave_path());
  EXPECT_EQ(pty.SlaveBaud(), 9600);
  port->Configure(115200, false);
  EXPECT_EQ(pty.SlaveBaud(), 115200);
  port->Configure(921600, true);
  EXPECT_EQ(pty.SlaveBaud(), 921600);
  EXPECT_TRUE(port->hardware_handshake());
  // NDI's non-standard rates go through termios2.
  port->Configure(1228739, false);
  EXPECT_EQ(pty.SlaveBaud(), 1228739);
  port->Configure(14400, false);
  EXPECT_EQ(pty.SlaveBaud(), 14400);
}

TEST(SerialPort, RefusesRatesNdiDoesNotOffer) {
  sim::PseudoTerminal pty;
  auto port = SerialPort::Open(pty.slave_path());
  EXPECT_THROW(port->Configure(12345, false), IoError);
  EXPECT_EQ(port->baud(), 9600);
}

TEST(SerialPort, MissingDeviceNamesThePath) {
  try {
    SerialPort::Open("/dev/ttyNOSUCHDEVICE7");
    FAIL();
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/ttyNOSUCHDEVICE7"), std::string::npos);
  }
}

TEST(SerialPort, BreakOnAPtyIsHarmless) {
  sim::PseudoTerminal pty;
  auto port = SerialPort::Open(pty.slave_path());
  EXPECT_NO_THROW(port->SendBreak());
}

TEST(CommCodes, MatchTheCombinedApi) {
  EXPECT_EQ(BaudForCommCode(0), 9600);
  EXPECT_EQ(BaudForCommCode(5), 115200);
  EXPECT_EQ(BaudForCommCode(7), 1228739);
  EXPECT_EQ(BaudForCommCode(8), -1);
  EXPECT_EQ(CommCodeForBaud(921600), 6);
  EXPECT_EQ(CommCodeForBaud(230400), -1);
}

TEST(UsbDiscovery, ParsesIds) {
  const std::optional<UsbId> id = ParseUsbId("0403:6001");
  ASSERT_TRUE(id.has_value());
  EXPECT_EQ(id->vendor, 0x0403);
  EXPECT_EQ(id->product, 0x6001);
  EXPECT_EQ(ToString(*id), "0403:6001");
  EXPECT_FALSE(ParseUsbId("403:6001"));
  EXPECT_FALSE(ParseUsbId("0403-6001"));
  EXPECT_FALSE(ParseUsbId("04x3:6001"));
  EXPECT_FALSE(ParseUsbId("+403:6001"));
}

TEST(UsbDiscovery, NothingFoundSaysWhatWasSearchedFor) {
  // No tracker has this id; the message must say what was looked for and what to do.
  try {
    ResolveAutoSerialPort({{0xfffe, 0xfffd}});
    FAIL() << "found a device with a made-up id";
  } catch (const IoError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("fffe:fffd"), std::string::npos) << message;
    EXPECT_NE(message.find("/dev/ttyUSB0"), std::string::npos) << message;
  }
}

}  // namespace
}  // namespace ostnav::server
