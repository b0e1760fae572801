#include "sim/pty.h"

#include <fcntl.h>
#include <stdlib.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace ostnav::sim {

int CustomBaud(int fd);  // sim/pty_custom_baud.cc: termios2 cannot share a file with <termios.h>

namespace {

int BaudFromSpeed(speed_t speed) {
  switch (speed) {
    case B9600:
      return 9600;
    case B19200:
      return 19200;
    case B38400:
      return 38400;
    case B57600:
      return 57600;
    case B115200:
      return 115200;
    case B230400:
      return 230400;
    case B921600:
      return 921600;
    default:
      return -1;  // a custom (BOTHER) rate: 14400 or 1228739
  }
}

}  // namespace

PseudoTerminal::PseudoTerminal() {
  const int master = ::posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (master < 0) throw IoError(std::string("pty: posix_openpt: ") + std::strerror(errno));
  if (::grantpt(master) != 0 || ::unlockpt(master) != 0) {
    const std::string reason = std::strerror(errno);
    ::close(master);
    throw IoError("pty: cannot unlock: " + reason);
  }
  char name[128] = {};
  if (::ptsname_r(master, name, sizeof(name)) != 0) {
    const std::string reason = std::strerror(errno);
    ::close(master);
    throw IoError("pty: ptsname: " + reason);
  }
  slave_path_ = name;
  // Raw on the device side too: the simulator must see every byte as sent.
  termios tio{};
  ::tcgetattr(master, &tio);
  ::cfmakeraw(&tio);
  ::tcsetattr(master, TCSANOW, &tio);
  master_ = std::make_unique<FdStream>(master, "pty " + slave_path_);
  slave_keepalive_ = ::open(name, O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (slave_keepalive_ >= 0) {
    termios slave{};
    ::tcgetattr(slave_keepalive_, &slave);
    ::cfmakeraw(&slave);
    ::tcsetattr(slave_keepalive_, TCSANOW, &slave);
  }
}

PseudoTerminal::~PseudoTerminal() {
  if (slave_keepalive_ >= 0) ::close(slave_keepalive_);
}

int PseudoTerminal::SlaveBaud() const {
  termios tio{};
  if (slave_keepalive_ < 0 || ::tcgetattr(slave_keepalive_, &tio) != 0) return -1;
  const int standard = BaudFromSpeed(::cfgetospeed(&tio));
  return standard > 0 ? standard : CustomBaud(slave_keepalive_);
}

}  // namespace ostnav::sim
