#include "core/byte_stream.h"

#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>

namespace ostnav {
namespace {

bool IsPeerGone(int error) {
  return error == EPIPE || error == ECONNRESET || error == EIO || error == ENXIO ||
         error == ENODEV || error == ENOTCONN;
}

}  // namespace

FdStream::FdStream(int fd, std::string description)
    : fd_(fd), description_(std::move(description)) {}

FdStream::~FdStream() {
  if (fd_ >= 0) ::close(fd_);
}

void FdStream::Write(std::string_view bytes) {
  std::size_t written = 0;
  while (written < bytes.size()) {
    // MSG_NOSIGNAL is socket-only; SIGPIPE is ignored process-wide by the programs instead.
    const ssize_t n = ::write(fd_, bytes.data() + written, bytes.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno == EAGAIN || errno == EWOULDBLOCK) {
        pollfd p{fd_, POLLOUT, 0};
        ::poll(&p, 1, 100);
        continue;
      }
      const std::string reason = std::strerror(errno);
      if (IsPeerGone(errno)) throw ConnectionClosed(description_ + ": " + reason);
      throw IoError(description_ + ": write failed: " + reason);
    }
    written += static_cast<std::size_t>(n);
  }
}

std::size_t FdStream::Read(std::string& out, std::size_t max_bytes, double timeout_s) {
  pollfd p{fd_, POLLIN, 0};
  const int timeout_ms = timeout_s <= 0 ? 0 : static_cast<int>(std::ceil(timeout_s * 1000.0));
  int ready;
  do {
    ready = ::poll(&p, 1, timeout_ms);
  } while (ready < 0 && errno == EINTR);
  if (ready < 0) throw IoError(description_ + ": poll failed: " + std::strerror(errno));
  if (ready == 0) return 0;
  if ((p.revents & POLLIN) == 0 && (p.revents & (POLLHUP | POLLERR | POLLNVAL)) != 0) {
    throw ConnectionClosed(description_ + ": the other end hung up");
  }
  const std::size_t old_size = out.size();
  out.resize(old_size + max_bytes);
  ssize_t n;
  do {
    n = ::read(fd_, out.data() + old_size, max_bytes);
  } while (n < 0 && errno == EINTR);
  if (n < 0) {
    out.resize(old_size);
    if (errno == EAGAIN || errno == EWOULDBLOCK) return 0;
    const std::string reason = std::strerror(errno);
    if (IsPeerGone(errno)) throw ConnectionClosed(description_ + ": " + reason);
    throw IoError(description_ + ": read failed: " + reason);
  }
  out.resize(old_size + static_cast<std::size_t>(n));
  if (n == 0) throw ConnectionClosed(description_ + ": closed by the other end");
  return static_cast<std::size_t>(n);
}

void FdStream::DiscardInput() {
  // A tty has a kernel queue to flush; for a socket, drain what is there without waiting.
  if (::isatty(fd_)) {
    ::tcflush(fd_, TCIFLUSH);
  }
  char buffer[4096];
  while (true) {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, 0) <= 0 || (p.revents & POLLIN) == 0) return;
    const ssize_t n = ::read(fd_, buffer, sizeof(buffer));
    if (n <= 0) return;
  }
}

}  // namespace ostnav
