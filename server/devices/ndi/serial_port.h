#pragma once
// A serial port for an NDI tracker: raw 8N1, the baud rates the Combined API's COMM command
// offers (including 14 400 and 1 228 739, set through termios2), optional RTS/CTS hardware
// handshake, and the serial break that resets the tracker to 9600 baud.

#include "core/byte_stream.h"

#include <memory>
#include <string>

namespace ostnav::server {

class SerialPort : public FdStream {
 public:
  // Opens `path` (e.g. /dev/ttyUSB0, or a pseudo-terminal's slave) at 9600 8N1, no handshake:
  // the state a tracker is in after power-up or a break. Throws IoError naming the path.
  static std::unique_ptr<SerialPort> Open(const std::string& path);

  // Throws IoError for a rate the COMM command does not offer or the port refuses.
  void Configure(int baud, bool hardware_handshake);
  // A break of about 0.25 s (tcsendbreak): the tracker resets and answers RESET at 9600 baud.
  void SendBreak();

  int baud() const { return baud_; }
  bool hardware_handshake() const { return hardware_handshake_; }
  const std::string& path() const { return path_; }

 private:
  SerialPort(int fd, std::string path);
  std::string path_;
  int baud_ = 9600;
  bool hardware_handshake_ = false;
};

// The baud rates of NDI's COMM command, by its code digit: 0=9600 ... 7=1228739.
// Returns -1 for a code outside 0..7; CommCodeForBaud returns -1 for a rate NDI does not offer.
int BaudForCommCode(int code);
int CommCodeForBaud(int baud);

}  // namespace ostnav::server
