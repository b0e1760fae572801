// The output rate of a tty set with termios2 (BOTHER), such as NDI's 14 400 and 1 228 739 baud.
// Kept apart because <asm/termbits.h> and <termios.h> cannot be included together.
#include <asm/termbits.h>
#include <sys/ioctl.h>

namespace ostnav::sim {

int CustomBaud(int fd) {
  termios2 tio{};
  if (::ioctl(fd, TCGETS2, &tio) != 0) return -1;
  return static_cast<int>(tio.c_ospeed);
}

}  // namespace ostnav::sim
