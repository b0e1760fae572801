#pragma once
// A two-way byte stream with read timeouts: what a device driver or a protocol client talks
// through, whether the other end is a serial port, a pseudo-terminal or a TCP socket.
//
// FdStream implements it over a POSIX file descriptor. Reads never block longer than asked;
// a peer that has gone (EOF, hang-up, reset) is reported as ConnectionClosed, so callers can
// mark their tools MISSING at once and reconnect.

#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>

namespace ostnav {

class IoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The other end closed the stream (or the device vanished).
class ConnectionClosed : public IoError {
 public:
  using IoError::IoError;
};

class ByteStream {
 public:
  virtual ~ByteStream() = default;
  // Writes every byte or throws (IoError, or ConnectionClosed when the peer is gone).
  virtual void Write(std::string_view bytes) = 0;
  // Waits at most timeout_s for data, then appends what is available (at most max_bytes) to
  // `out`. Returns the number of bytes appended: 0 means the timeout passed with nothing to read.
  virtual std::size_t Read(std::string& out, std::size_t max_bytes, double timeout_s) = 0;
  // Throws away anything received and not yet read (as ndicapi does before each command).
  virtual void DiscardInput() = 0;
  // "serial /dev/ttyUSB0", "tcp 127.0.0.1:8765": for log lines.
  virtual std::string Describe() const = 0;
};

// A ByteStream over a file descriptor it owns (closed on destruction).
class FdStream : public ByteStream {
 public:
  FdStream(int fd, std::string description);
  ~FdStream() override;
  FdStream(const FdStream&) = delete;
  FdStream& operator=(const FdStream&) = delete;

  void Write(std::string_view bytes) override;
  std::size_t Read(std::string& out, std::size_t max_bytes, double timeout_s) override;
  void DiscardInput() override;
  std::string Describe() const override { return description_; }

  int fd() const { return fd_; }

 private:
  int fd_;
  std::string description_;
};

}  // namespace ostnav
