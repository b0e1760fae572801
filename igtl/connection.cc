#include "igtl/connection.h"

#include "core/clock.h"
#include "core/tcp.h"

#include <algorithm>
#include <csignal>
#include <string_view>
#include <utility>

namespace ostnav::igtl {
namespace {

void IgnoreSigpipeOnce() {
  static const bool ignored = [] {
    std::signal(SIGPIPE, SIG_IGN);
    return true;
  }();
  (void)ignored;
}

// One read asks for at most this much: a few hundred transforms.
constexpr std::size_t kReadChunk = 64 * 1024;

}  // namespace

Connection::Connection(std::unique_ptr<ByteStream> stream, std::uint64_t max_body_size)
    : stream_(std::move(stream)),
      peer_(stream_->Describe()),
      send_mutex_(std::make_unique<std::mutex>()),
      decoder_(max_body_size) {
  IgnoreSigpipeOnce();
}

Connection Connection::Connect(const std::string& host, int port, double timeout_s,
                               std::uint64_t max_body_size) {
  return Connection(TcpConnect(host, port, timeout_s), max_body_size);
}

Connection::Connection(Connection&&) noexcept = default;
Connection& Connection::operator=(Connection&&) noexcept = default;
Connection::~Connection() = default;

void Connection::Send(const Message& message) {
  std::vector<std::uint8_t> bytes;
  AppendEncoded(message, bytes);
  SendEncoded(bytes);
}

void Connection::SendEncoded(std::span<const std::uint8_t> bytes) {
  std::lock_guard lock(*send_mutex_);
  stream_->Write(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

std::optional<Message> Connection::Receive(double timeout_s) {
  // Wait for bytes only when nothing complete is buffered already.
  const double deadline_s = NowSeconds() + timeout_s;
  while (true) {
    if (auto item = decoder_.Next()) {
      if (auto* message = std::get_if<Message>(&*item)) return std::move(*message);
      std::string what = peer_;
      what += ": ";
      what += std::get<StreamError>(*item).message;
      throw ProtocolError(what);
    }
    read_buffer_.clear();
    const double remaining_s = std::max(0.0, deadline_s - NowSeconds());
    if (stream_->Read(read_buffer_, kReadChunk, remaining_s) == 0) return std::nullopt;
    decoder_.Feed(
        std::span(reinterpret_cast<const std::uint8_t*>(read_buffer_.data()), read_buffer_.size()));
  }
}

std::size_t Connection::buffered_bytes() const {
  return decoder_.buffered();
}

}  // namespace ostnav::igtl
