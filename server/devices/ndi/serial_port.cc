#include "server/devices/ndi/serial_port.h"

// termios2 (for rates without a Bnnn constant) clashes with <termios.h>, so this file uses only
// the kernel's definitions and ioctl.
#include <asm/termbits.h>
#include <fcntl.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>

namespace ostnav::server {
namespace {

constexpr std::array<int, 8> kCommBauds = {9600,  14400,  19200,  38400,
                                           57600, 115200, 921600, 1228739};

// The standard Bnnn code for a rate, or BOTHER for the rates that only termios2 can set.
tcflag_t SpeedCode(int baud) {
  switch (baud) {
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 230400:
      return B230400;
    case 921600:
      return B921600;
    default:
      return BOTHER;
  }
}

[[noreturn]] void Fail(const std::string& path, const std::string& what) {
  throw IoError("serial " + path + ": " + what + ": " + std::strerror(errno));
}

}  // namespace

int BaudForCommCode(int code) {
  return code >= 0 && code < static_cast<int>(kCommBauds.size()) ? kCommBauds[code] : -1;
}

int CommCodeForBaud(int baud) {
  for (std::size_t i = 0; i < kCommBauds.size(); ++i) {
    if (kCommBauds[i] == baud) return static_cast<int>(i);
  }
  return -1;
}

SerialPort::SerialPort(int fd, std::string path)
    : FdStream(fd, "serial " + path), path_(std::move(path)) {}

std::unique_ptr<SerialPort> SerialPort::Open(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (fd < 0) Fail(path, "cannot open");
  std::unique_ptr<SerialPort> port(new SerialPort(fd, path));
  port->Configure(9600, false);
  return port;
}

void SerialPort::Configure(int baud, bool hardware_handshake) {
  if (CommCodeForBaud(baud) < 0 && baud != 230400) {
    errno = EINVAL;
    Fail(path_, "baud rate " + std::to_string(baud) + " is not one NDI's COMM offers");
  }
  termios2 tio{};
  if (::ioctl(fd(), TCGETS2, &tio) != 0) Fail(path_, "cannot read the line settings");
  // Raw mode, 8 data bits, no parity, one stop bit: the Combined API's framing, and binary BX
  // replies need all 8 bits untouched.
  tio.c_iflag &= ~(IGNBRK | BRKINT | PARMRK | ISTRIP | INLCR | IGNCR | ICRNL | IXON | IXOFF);
  tio.c_oflag &= ~OPOST;
  tio.c_lflag &= ~(ECHO | ECHONL | ICANON | ISIG | IEXTEN);
  tio.c_cflag &= ~(CSIZE | PARENB | CSTOPB | CRTSCTS | CBAUD | (CBAUD << IBSHIFT));
  tio.c_cflag |= CS8 | CREAD | CLOCAL | SpeedCode(baud);
  if (hardware_handshake) tio.c_cflag |= CRTSCTS;
  tio.c_ispeed = static_cast<speed_t>(baud);
  tio.c_ospeed = static_cast<speed_t>(baud);
  tio.c_cc[VMIN] = 1;
  tio.c_cc[VTIME] = 0;
  if (::ioctl(fd(), TCSETS2, &tio) != 0) {
    Fail(path_, "cannot set " + std::to_string(baud) + " baud");
  }
  baud_ = baud;
  hardware_handshake_ = hardware_handshake;
}

void SerialPort::SendBreak() {
  // TCSBRK with 0 sends a break of 0.25 to 0.5 s, as NDI's sample does with tcsendbreak(fd, 0).
  if (::ioctl(fd(), TCSBRK, 0) != 0) Fail(path_, "cannot send a break");
}

}  // namespace ostnav::server
