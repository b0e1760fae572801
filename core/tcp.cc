#include "core/tcp.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>

namespace ostnav {
namespace {

std::string Endpoint(const std::string& host, int port) {
  return host + ":" + std::to_string(port);
}

void SetNoDelay(int fd) {
  const int one = 1;
  ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof(one));
}

}  // namespace

std::unique_ptr<FdStream> TcpConnect(const std::string& host, int port, double timeout_s) {
  const std::string where = Endpoint(host, port);
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* found = nullptr;
  if (const int rc = ::getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &found);
      rc != 0) {
    throw IoError("tcp " + where + ": cannot resolve: " + ::gai_strerror(rc));
  }
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (fd < 0) {
    ::freeaddrinfo(found);
    throw IoError("tcp " + where + ": socket: " + std::strerror(errno));
  }
  int rc = ::connect(fd, found->ai_addr, found->ai_addrlen);
  ::freeaddrinfo(found);
  if (rc != 0 && errno == EINPROGRESS) {
    pollfd p{fd, POLLOUT, 0};
    rc = ::poll(&p, 1, static_cast<int>(std::ceil(timeout_s * 1000)));
    if (rc == 0) {
      ::close(fd);
      throw IoError("tcp " + where + ": connect timed out after " + std::to_string(timeout_s) +
                    " s");
    }
    int error = 0;
    socklen_t length = sizeof(error);
    ::getsockopt(fd, SOL_SOCKET, SO_ERROR, &error, &length);
    rc = error == 0 ? 0 : -1;
    errno = error;
  }
  if (rc != 0) {
    const std::string reason = std::strerror(errno);
    ::close(fd);
    throw IoError("tcp " + where + ": cannot connect: " + reason);
  }
  // Back to blocking: FdStream waits with poll before every read.
  ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) & ~O_NONBLOCK);
  SetNoDelay(fd);
  return std::make_unique<FdStream>(fd, "tcp " + where);
}

TcpListener::TcpListener(int port, const std::string& bind_address) : address_(bind_address) {
  fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw IoError("tcp listen: socket: " + std::string(std::strerror(errno)));
  const int one = 1;
  ::setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<std::uint16_t>(port));
  if (::inet_pton(AF_INET, bind_address.c_str(), &address.sin_addr) != 1) {
    ::close(fd_);
    throw IoError("tcp listen: '" + bind_address + "' is not an IPv4 address");
  }
  if (::bind(fd_, reinterpret_cast<sockaddr*>(&address), sizeof(address)) != 0 ||
      ::listen(fd_, 16) != 0) {
    const std::string reason = std::strerror(errno);
    ::close(fd_);
    throw IoError("tcp listen on " + Endpoint(bind_address, port) + ": " + reason);
  }
  socklen_t length = sizeof(address);
  ::getsockname(fd_, reinterpret_cast<sockaddr*>(&address), &length);
  port_ = ntohs(address.sin_port);
}

TcpListener::~TcpListener() {
  if (fd_ >= 0) ::close(fd_);
}

std::unique_ptr<FdStream> TcpListener::Accept(double timeout_s) {
  pollfd p{fd_, POLLIN, 0};
  int ready;
  do {
    ready = ::poll(&p, 1, static_cast<int>(std::ceil(std::max(0.0, timeout_s) * 1000)));
  } while (ready < 0 && errno == EINTR);
  if (ready <= 0) return nullptr;
  sockaddr_in peer{};
  socklen_t length = sizeof(peer);
  const int fd = ::accept4(fd_, reinterpret_cast<sockaddr*>(&peer), &length, SOCK_CLOEXEC);
  if (fd < 0) return nullptr;
  SetNoDelay(fd);
  char text[INET_ADDRSTRLEN] = {};
  ::inet_ntop(AF_INET, &peer.sin_addr, text, sizeof(text));
  return std::make_unique<FdStream>(fd, "tcp client " + Endpoint(text, ntohs(peer.sin_port)));
}

}  // namespace ostnav
