#include "server/network/igtl_server.h"

#include "core/clock.h"
#include "core/logging.h"
#include "core/tcp.h"
#include "server/network/client_session.h"
#include "server/network/frame_encoding.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>

namespace ostnav::server {
namespace {

constexpr double kAcceptPollS = 0.05;  // how often the accept thread looks at the stop flag
// Counters of this many past clients are kept for Clients(); older ones are forgotten.
constexpr std::size_t kFinishedClientsKept = 1000;
// A small kernel send buffer, so that a client that stops reading fills it within a fraction of
// a second and is noticed as stuck, instead of hiding megabytes of old poses in the kernel.
constexpr int kSocketSendBufferBytes = 64 * 1024;

// The peer's numeric address and port.
std::pair<std::string, int> PeerOf(int fd) {
  sockaddr_storage peer{};
  socklen_t length = sizeof(peer);
  if (::getpeername(fd, reinterpret_cast<sockaddr*>(&peer), &length) != 0) return {"?", 0};
  char text[INET6_ADDRSTRLEN] = {};
  if (peer.ss_family == AF_INET) {
    const auto* in = reinterpret_cast<const sockaddr_in*>(&peer);
    ::inet_ntop(AF_INET, &in->sin_addr, text, sizeof(text));
    return {text, ntohs(in->sin_port)};
  }
  const auto* in6 = reinterpret_cast<const sockaddr_in6*>(&peer);
  ::inet_ntop(AF_INET6, &in6->sin6_addr, text, sizeof(text));
  return {text, ntohs(in6->sin6_port)};
}

}  // namespace

struct IgtlServer::Impl {
  IgtlServerOptions options;
  IgtlServerHandlers handlers;
  std::unique_ptr<TcpListener> listener;
  int port = 0;

  std::atomic<bool> stopping{false};
  bool started = false;
  std::thread accept_thread;
  std::atomic<std::uint64_t> refused{0};
  std::uint64_t next_id = 1;  // accept thread only

  mutable std::mutex clients_mutex;  // guards sessions, finished and warned_names
  std::vector<std::unique_ptr<ClientSession>> sessions;  // running (or ending) sessions
  std::vector<ClientCounters> finished;                  // counters of sessions joined
  std::set<std::string> warned_names;  // transforms that could not be encoded, logged once

  mutable std::mutex last_frame_mutex;
  std::shared_ptr<const PublishedFrame> last_frame;

  void AcceptLoop();
  void Accept(std::unique_ptr<FdStream> stream);
  bool Allowed(const std::string& address) const;
  // Joins the sessions that have ended; caller holds clients_mutex.
  void ReapFinishedLocked();
  void KeepFinishedLocked(ClientCounters counters);
};

bool IgtlServer::Impl::Allowed(const std::string& address) const {
  const auto& allow = options.config.allow;
  return std::find(allow.begin(), allow.end(), address) != allow.end();
}

void IgtlServer::Impl::AcceptLoop() {
  while (!stopping.load()) {
    std::unique_ptr<FdStream> stream;
    try {
      stream = listener->Accept(kAcceptPollS);
    } catch (const std::exception& e) {
      OSTNAV_LOG_WARNING("igtl server: accept failed: " << e.what());
    }
    if (stream) Accept(std::move(stream));
    std::lock_guard lock(clients_mutex);
    ReapFinishedLocked();
  }
}

void IgtlServer::Impl::Accept(std::unique_ptr<FdStream> stream) {
  const auto [address, peer_port] = PeerOf(stream->fd());
  if (!Allowed(address)) {
    refused.fetch_add(1);
    OSTNAV_LOG_WARNING("igtl server: refused a connection from " << address << ':' << peer_port
                                                                 << " (not on the allow-list)");
    return;  // the stream's destructor closes it
  }
  ::setsockopt(stream->fd(), SOL_SOCKET, SO_SNDBUF, &kSocketSendBufferBytes,
               sizeof(kSocketSendBufferBytes));
  ClientInfo info;
  info.id = next_id++;
  info.address = address;
  info.port = peer_port;
  SessionServices services;
  services.options = &options;
  services.handlers = &handlers;
  services.last_frame = [this] {
    std::lock_guard lock(last_frame_mutex);
    return last_frame;
  };
  auto session = std::make_unique<ClientSession>(info, std::move(stream), std::move(services));
  session->Start();
  OSTNAV_LOG_INFO("igtl server: client #" << info.id << ' ' << address << ':' << peer_port
                                          << " connected");
  std::lock_guard lock(clients_mutex);
  sessions.push_back(std::move(session));
}

void IgtlServer::Impl::ReapFinishedLocked() {
  for (auto it = sessions.begin(); it != sessions.end();) {
    if ((*it)->finished()) {
      (*it)->Join();
      KeepFinishedLocked((*it)->Counters());
      it = sessions.erase(it);
    } else {
      ++it;
    }
  }
}

void IgtlServer::Impl::KeepFinishedLocked(ClientCounters counters) {
  finished.push_back(std::move(counters));
  if (finished.size() > kFinishedClientsKept) finished.erase(finished.begin());
}

IgtlServer::IgtlServer(IgtlServerOptions options, IgtlServerHandlers handlers)
    : impl_(std::make_unique<Impl>()) {
  impl_->options = std::move(options);
  impl_->handlers = std::move(handlers);
  impl_->listener =
      std::make_unique<TcpListener>(impl_->options.config.port, impl_->options.config.bind_address);
  impl_->port = impl_->listener->port();
}

IgtlServer::~IgtlServer() {
  Stop();
}

void IgtlServer::Start() {
  if (impl_->started) throw std::logic_error("IgtlServer::Start called twice");
  impl_->started = true;
  impl_->accept_thread = std::thread([impl = impl_.get()] { impl->AcceptLoop(); });
  OSTNAV_LOG_INFO("igtl server: listening on " << impl_->options.config.bind_address << ':'
                                               << impl_->port);
}

void IgtlServer::Stop() {
  if (impl_->stopping.exchange(true)) return;
  if (impl_->accept_thread.joinable()) impl_->accept_thread.join();
  // Closed before the clients are, so a client that reconnects at once is refused instead of
  // waiting in a backlog nobody accepts from; and a restarted server can bind the port again.
  impl_->listener.reset();
  std::vector<std::unique_ptr<ClientSession>> sessions;
  {
    std::lock_guard lock(impl_->clients_mutex);
    sessions.swap(impl_->sessions);
  }
  for (auto& session : sessions) session->Disconnect("server stopping");
  for (auto& session : sessions) session->Join();
  std::lock_guard lock(impl_->clients_mutex);
  for (auto& session : sessions) impl_->KeepFinishedLocked(session->Counters());
}

int IgtlServer::port() const {
  return impl_->port;
}

void IgtlServer::Publish(const PublishedFrame& frame) {
  {
    auto shared = std::make_shared<const PublishedFrame>(frame);
    std::lock_guard lock(impl_->last_frame_mutex);
    impl_->last_frame = std::move(shared);
  }
  // Each encoding is made at most once, when the first client that needs it is served.
  FrameEncoding encoding(frame);
  std::lock_guard lock(impl_->clients_mutex);
  for (const auto& session : impl_->sessions) {
    if (!session->connected()) continue;
    const std::uint16_t version = session->header_version();
    SendItem item;
    item.sequence = frame.sequence;
    item.parts[0] = encoding.Transforms(version);
    if (session->TrackingDataDue(frame.time_s)) item.parts[1] = encoding.TrackingData(version);
    session->PushFrame(std::move(item));
  }
  for (const std::string& problem : encoding.problems()) {
    if (impl_->warned_names.insert(problem).second) {
      OSTNAV_LOG_WARNING("igtl server: cannot send a published transform: " << problem);
    }
  }
}

void IgtlServer::Broadcast(const igtl::Message& message) {
  igtl::Message v1 = message;
  v1.header_version = igtl::kHeaderVersion1;
  v1.metadata = {};
  v1.message_id = 0;
  igtl::Message v2 = message;
  v2.header_version = igtl::kHeaderVersion2;
  const std::array<SharedBytes, 2> encoded = {
      std::make_shared<const std::vector<std::uint8_t>>(igtl::Encode(v1)),
      std::make_shared<const std::vector<std::uint8_t>>(igtl::Encode(v2))};
  std::lock_guard lock(impl_->clients_mutex);
  for (const auto& session : impl_->sessions) {
    if (!session->connected()) continue;
    session->PushMessage(encoded[session->header_version() == igtl::kHeaderVersion2 ? 1 : 0]);
  }
}

std::vector<ClientCounters> IgtlServer::Clients() const {
  std::lock_guard lock(impl_->clients_mutex);
  std::vector<ClientCounters> all = impl_->finished;
  for (const auto& session : impl_->sessions) all.push_back(session->Counters());
  std::sort(all.begin(), all.end(),
            [](const ClientCounters& a, const ClientCounters& b) { return a.info.id < b.info.id; });
  return all;
}

std::size_t IgtlServer::connected_clients() const {
  std::lock_guard lock(impl_->clients_mutex);
  return static_cast<std::size_t>(
      std::count_if(impl_->sessions.begin(), impl_->sessions.end(),
                    [](const std::unique_ptr<ClientSession>& s) { return s->connected(); }));
}

std::uint64_t IgtlServer::refused_connections() const {
  return impl_->refused.load();
}

}  // namespace ostnav::server
