#pragma once
// TCP on loopback or a configured address: a client connection and a listener, both giving
// ByteStreams. Listeners bind to 127.0.0.1 unless told otherwise (network services in a
// hospital must not appear on the network by accident).

#include "core/byte_stream.h"

#include <memory>
#include <string>

namespace ostnav {

// Connects within timeout_s (TCP_NODELAY set: poses are small and late is useless).
// Throws IoError naming the address and the reason.
std::unique_ptr<FdStream> TcpConnect(const std::string& host, int port, double timeout_s);

class TcpListener {
 public:
  // Port 0 picks a free port (see port()). Throws IoError naming the address and the reason.
  explicit TcpListener(int port, const std::string& bind_address = "127.0.0.1");
  ~TcpListener();
  TcpListener(const TcpListener&) = delete;
  TcpListener& operator=(const TcpListener&) = delete;

  // Waits at most timeout_s for a client; nullptr on timeout.
  std::unique_ptr<FdStream> Accept(double timeout_s);
  int port() const { return port_; }
  const std::string& address() const { return address_; }

 private:
  int fd_ = -1;
  int port_ = 0;
  std::string address_;
};

}  // namespace ostnav
