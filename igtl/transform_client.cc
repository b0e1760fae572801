#include "igtl/transform_client.h"

#include "core/clock.h"
#include "core/logging.h"
#include "igtl/connection.h"
#include "igtl/query_messages.h"
#include "igtl/transform_message.h"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <map>
#include <mutex>
#include <thread>

namespace ostnav::igtl {
namespace {

constexpr double kReceivePollS = 0.05;  // how often the thread looks at the stop flag

std::chrono::duration<double> Seconds(double s) {
  return std::chrono::duration<double>(s);
}

}  // namespace

struct TransformClient::Impl {
  TransformClientOptions options;
  std::string where;  // "127.0.0.1:18944" for log lines

  mutable std::mutex mutex;                 // guards everything below
  mutable std::condition_variable changed;  // on connect, transform, reply and stop
  bool stopping = false;
  std::shared_ptr<Connection> connection;  // set while connected
  std::uint64_t connections = 0;
  std::map<std::string, LatestTransform> latest;
  std::optional<Status> status;
  std::map<std::uint32_t, Command> replies;  // RTS_COMMANDs not yet collected, by ID

  std::thread thread;

  void Run();
  void ServeConnection(const std::shared_ptr<Connection>& connection);
  void Handle(const Message& message);
  // Waits (interruptibly) for `s`; false if stopping.
  bool SleepUnlessStopping(double s);
};

bool TransformClient::Impl::SleepUnlessStopping(double s) {
  std::unique_lock lock(mutex);
  changed.wait_for(lock, Seconds(s), [&] { return stopping; });
  return !stopping;
}

void TransformClient::Impl::Run() {
  double backoff_s = options.reconnect_initial_s;
  bool logged_failure = false;  // one log line per outage, not one per attempt
  while (true) {
    {
      std::lock_guard lock(mutex);
      if (stopping) return;
    }
    std::shared_ptr<Connection> made;
    try {
      made = std::make_shared<Connection>(Connection::Connect(
          options.host, options.port, options.connect_timeout_s, options.max_body_size));
      if (options.request_header_version_2) {
        made->Send(MakeQueryMessage(kGetStatusType, "", 0, kHeaderVersion2));
      }
    } catch (const std::exception& e) {
      if (!logged_failure) {
        OSTNAV_LOG_INFO("igtl client: cannot connect to " << where << " (" << e.what()
                                                          << "); retrying");
        logged_failure = true;
      }
      if (!SleepUnlessStopping(backoff_s)) return;
      backoff_s = std::min(options.reconnect_max_s, backoff_s * 2);
      continue;
    }
    {
      std::lock_guard lock(mutex);
      if (stopping) return;
      connection = made;
      ++connections;
    }
    changed.notify_all();
    OSTNAV_LOG_INFO("igtl client: connected to " << where);
    logged_failure = false;
    backoff_s = options.reconnect_initial_s;
    ServeConnection(made);
    {
      std::lock_guard lock(mutex);
      connection.reset();
    }
    changed.notify_all();
  }
}

void TransformClient::Impl::ServeConnection(const std::shared_ptr<Connection>& connection) {
  try {
    while (true) {
      {
        std::lock_guard lock(mutex);
        if (stopping) return;
      }
      // Take every complete message before looking at the stop flag again.
      for (auto message = connection->Receive(kReceivePollS); message;
           message = connection->Receive(0)) {
        Handle(*message);
      }
    }
  } catch (const std::exception& e) {
    OSTNAV_LOG_WARNING("igtl client: connection to " << where << " lost: " << e.what());
  }
}

void TransformClient::Impl::Handle(const Message& message) {
  const double now_s = NowSeconds();
  try {
    if (message.type == kTransformType) {
      ReceivedTransform received = ReadPlusTransformMessage(message);
      {
        std::lock_guard lock(mutex);
        LatestTransform& slot = latest[received.name];
        slot.transform = std::move(received);
        slot.received_s = now_s;
        ++slot.count;
      }
      changed.notify_all();
    } else if (message.type == kStatusType) {
      Status received = ReadStatusMessage(message);
      std::lock_guard lock(mutex);
      status = std::move(received);
    } else if (message.type == kCommandReplyType) {
      Command reply = ReadCommandReplyMessage(message);
      {
        std::lock_guard lock(mutex);
        replies[reply.id] = std::move(reply);
      }
      changed.notify_all();
    }
  } catch (const ProtocolError& e) {
    // One bad message from the server is not a reason to lose the others.
    OSTNAV_LOG_WARNING("igtl client: ignoring a message from " << where << ": " << e.what());
  }
  if (options.on_message) options.on_message(message);
}

TransformClient::TransformClient(TransformClientOptions options) : impl_(std::make_unique<Impl>()) {
  impl_->options = std::move(options);
  impl_->where = impl_->options.host;
  impl_->where += ':';
  impl_->where += std::to_string(impl_->options.port);
  impl_->thread = std::thread([impl = impl_.get()] { impl->Run(); });
}

TransformClient::~TransformClient() {
  Stop();
}

void TransformClient::Stop() {
  {
    std::lock_guard lock(impl_->mutex);
    impl_->stopping = true;
  }
  impl_->changed.notify_all();
  if (impl_->thread.joinable()) impl_->thread.join();
}

bool TransformClient::connected() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->connection != nullptr;
}

std::uint64_t TransformClient::connections() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->connections;
}

bool TransformClient::WaitConnected(double timeout_s) const {
  std::unique_lock lock(impl_->mutex);
  return impl_->changed.wait_for(lock, Seconds(timeout_s),
                                 [&] { return impl_->connection != nullptr; });
}

std::optional<LatestTransform> TransformClient::Latest(const std::string& name) const {
  std::lock_guard lock(impl_->mutex);
  const auto found = impl_->latest.find(name);
  if (found == impl_->latest.end()) return std::nullopt;
  return found->second;
}

std::optional<LatestTransform> TransformClient::WaitForTransform(const std::string& name,
                                                                 std::uint64_t after_count,
                                                                 double timeout_s) const {
  std::unique_lock lock(impl_->mutex);
  const bool arrived = impl_->changed.wait_for(lock, Seconds(timeout_s), [&] {
    const auto found = impl_->latest.find(name);
    return found != impl_->latest.end() && found->second.count > after_count;
  });
  if (!arrived) return std::nullopt;
  return impl_->latest.at(name);
}

std::vector<std::string> TransformClient::Names() const {
  std::lock_guard lock(impl_->mutex);
  std::vector<std::string> names;
  for (const auto& [name, latest] : impl_->latest) names.push_back(name);
  return names;
}

std::optional<Status> TransformClient::LatestStatus() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->status;
}

bool TransformClient::Send(const Message& message) {
  std::vector<std::uint8_t> bytes;
  AppendEncoded(message, bytes);  // throws ProtocolError before anything is sent
  std::shared_ptr<Connection> connection;
  {
    std::lock_guard lock(impl_->mutex);
    connection = impl_->connection;
  }
  if (!connection) return false;
  try {
    connection->SendEncoded(bytes);
    return true;
  } catch (const IoError& e) {
    // The receiving thread sees the same failure and reconnects.
    OSTNAV_LOG_WARNING("igtl client: cannot send " << Describe(message.type, message.device_name)
                                                   << " to " << impl_->where << ": " << e.what());
    return false;
  }
}

std::optional<Command> TransformClient::SendCommand(const Command& command, double timeout_s) {
  return SendCommand(command, timeout_s, Metadata{});
}

std::optional<Command> TransformClient::SendCommand(const Command& command, double timeout_s,
                                                    const Metadata& metadata) {
  {
    std::lock_guard lock(impl_->mutex);
    impl_->replies.erase(command.id);  // a stale reply to an earlier command with this ID
  }
  Message message = MakeCommandMessage(
      "", command, ToIgtlTimestamp(UnixSecondsFromProcessSeconds(NowSeconds())), kHeaderVersion2);
  message.metadata = metadata;
  if (!Send(message)) return std::nullopt;
  std::unique_lock lock(impl_->mutex);
  if (!impl_->changed.wait_for(lock, Seconds(timeout_s),
                               [&] { return impl_->replies.count(command.id) > 0; })) {
    return std::nullopt;
  }
  Command reply = std::move(impl_->replies.at(command.id));
  impl_->replies.erase(command.id);
  return reply;
}

}  // namespace ostnav::igtl
