#pragma once
// A pseudo-terminal pair: the simulator serves on the master side, a driver opens the slave
// path (/dev/pts/N) exactly as it would open /dev/ttyUSB0.

#include "core/byte_stream.h"

#include <memory>
#include <string>

namespace ostnav::sim {

class PseudoTerminal {
 public:
  // Throws IoError with the system's reason.
  PseudoTerminal();
  ~PseudoTerminal();
  PseudoTerminal(const PseudoTerminal&) = delete;
  PseudoTerminal& operator=(const PseudoTerminal&) = delete;

  // The device side. Reads see what the driver writes to the slave.
  FdStream& master() { return *master_; }
  const std::string& slave_path() const { return slave_path_; }
  // The baud rate the driver set on its end (a pty carries the setting though not the timing).
  int SlaveBaud() const;
  // Note: Linux ptys do not carry a serial break (the driver's TCSBRK is a no-op there), so a
  // driver talking to the simulator over a pty must not depend on the RESET reply to a break;
  // real clients (ndicapi's probe) try INIT first and break only when INIT fails.

 private:
  std::unique_ptr<FdStream> master_;
  int slave_keepalive_ = -1;  // held open so the master never sees EIO between clients
  std::string slave_path_;
};

}  // namespace ostnav::sim
