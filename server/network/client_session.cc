#include "server/network/client_session.h"

#include "core/clock.h"
#include "core/logging.h"
#include "igtl/plus_transform.h"
#include "igtl/position_message.h"
#include "igtl/query_messages.h"
#include "igtl/stream_decoder.h"
#include "igtl/string_message.h"
#include "igtl/text_encoding.h"
#include "igtl/tracking_data_message.h"
#include "igtl/transform_message.h"
#include "server/commands/command_handler.h"
#include "server/network/frame_encoding.h"

#include <poll.h>
#include <sys/socket.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <iomanip>

namespace ostnav::server {
namespace {

constexpr int kPollMs = 50;  // how often a waiting thread looks at the closing flag
constexpr std::size_t kReadChunk = 64 * 1024;

std::uint16_t InitialHeaderVersion(IgtlHeaderVersion mode) {
  return mode == IgtlHeaderVersion::kV2 ? igtl::kHeaderVersion2 : igtl::kHeaderVersion1;
}

std::string StreamErrorReason(const igtl::StreamError& error) {
  std::string reason;
  switch (error.kind) {
    case igtl::StreamError::Kind::kNotAHeader:
      reason = "not a header: ";
      break;
    case igtl::StreamError::Kind::kBodyTooLarge:
      reason = "body too large: ";
      break;
    case igtl::StreamError::Kind::kBadCrc:
      reason = "bad CRC: ";
      break;
    case igtl::StreamError::Kind::kBadFraming:
      reason = "bad framing: ";
      break;
  }
  reason += error.message;
  return reason;
}

// The types ostnav's codec knows. Anything else disconnects the client: it is not speaking the
// protocol we serve (or not OpenIGTLink at all).
bool IsKnownType(std::string_view type) {
  return type == igtl::kTransformType || type == igtl::kPositionType ||
         type == igtl::kTrackingDataType || type == igtl::kStartTrackingDataType ||
         type == igtl::kStopTrackingDataType || type == igtl::kRtsTrackingDataType ||
         type == igtl::kStatusType || type == igtl::kStringType || type == igtl::kCommandType ||
         type == igtl::kCommandReplyType || igtl::IsEmptyQueryType(type);
}

std::string Where(const ClientInfo& info) {
  std::string where = "igtl client #";
  where += std::to_string(info.id);
  where += ' ';
  where += info.address;
  where += ':';
  where += std::to_string(info.port);
  return where;
}

}  // namespace

ClientSession::ClientSession(ClientInfo info, std::unique_ptr<FdStream> stream,
                             SessionServices services)
    : info_(std::move(info)),
      stream_(std::move(stream)),
      services_(std::move(services)),
      queue_(services_.options->client_queue_frames),
      header_version_(InitialHeaderVersion(services_.options->config.header_version)) {
  info_.header_version = header_version_.load();
}

ClientSession::~ClientSession() {
  Disconnect("server stopping");
  Join();
}

void ClientSession::Start() {
  threads_running_ = 2;
  reader_ = std::thread([this] {
    ReadLoop();
    --threads_running_;
  });
  writer_ = std::thread([this] {
    WriteLoop();
    --threads_running_;
  });
}

void ClientSession::Join() {
  if (reader_.joinable()) reader_.join();
  if (writer_.joinable()) writer_.join();
}

void ClientSession::Disconnect(const std::string& reason) {
  {
    std::lock_guard lock(mutex_);
    if (closing_.load()) return;
    disconnect_reason_ = reason;
    closing_ = true;
  }
  queue_.Close();
  // Wakes both threads (poll reports the shutdown); the descriptor stays open until destruction.
  ::shutdown(stream_->fd(), SHUT_RDWR);
  OSTNAV_LOG_INFO(Where(info_) << " disconnected: " << reason);
}

bool ClientSession::TrackingDataDue(double frame_time_s) {
  std::lock_guard lock(mutex_);
  if (!tracking_data_on_) return false;
  // A little slack so that a 10 ms resolution at 100 Hz publishing does not skip every other.
  if (frame_time_s - last_tracking_data_s_ < tracking_data_resolution_s_ - 5e-4) return false;
  last_tracking_data_s_ = frame_time_s;
  return true;
}

ClientCounters ClientSession::Counters() const {
  ClientCounters counters;
  counters.info = info_;
  counters.info.header_version = header_version_.load();
  counters.frames_sent = frames_sent_.load();
  counters.frames_dropped = queue_.frames_dropped();
  counters.messages_received = messages_received_.load();
  std::lock_guard lock(mutex_);
  counters.connected = !closing_.load();
  counters.disconnect_reason = disconnect_reason_;
  return counters;
}

// ---- writing ----

void ClientSession::WriteLoop() {
  while (!closing_.load()) {
    std::optional<SendItem> item = queue_.Pop(kPollMs / 1000.0);
    if (!item) continue;
    for (const SharedBytes& part : item->parts) {
      if (part && !part->empty() && !SendAll(*part)) return;
    }
    if (item->frame) ++frames_sent_;
  }
}

bool ClientSession::SendAll(const std::vector<std::uint8_t>& bytes) {
  const double timeout_s = services_.options->stuck_client_timeout_s;
  const int fd = stream_->fd();
  std::size_t sent = 0;
  double last_progress_s = NowSeconds();
  while (sent < bytes.size()) {
    const ssize_t n =
        ::send(fd, bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n > 0) {
      sent += static_cast<std::size_t>(n);
      last_progress_s = NowSeconds();
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      if (closing_.load()) return false;
      const double waited_s = NowSeconds() - last_progress_s;
      if (waited_s >= timeout_s) {
        std::ostringstream reason;
        reason << "stuck: no byte accepted for " << std::fixed << std::setprecision(1) << timeout_s
               << " s";
        Disconnect(reason.str());
        return false;
      }
      const int wait_ms =
          std::clamp(static_cast<int>(std::ceil((timeout_s - waited_s) * 1000)), 1, kPollMs);
      pollfd p{fd, POLLOUT, 0};
      ::poll(&p, 1, wait_ms);
      continue;
    }
    std::string reason = "connection lost while sending: ";
    reason += std::strerror(errno);
    Disconnect(reason);
    return false;
  }
  return true;
}

void ClientSession::ReplyBytes(SharedBytes bytes) {
  SendItem item;
  item.parts[0] = std::move(bytes);
  if (!queue_.PushReply(std::move(item)) && !closing_.load()) {
    OSTNAV_LOG_WARNING(Where(info_) << ": too many replies waiting; one dropped");
  }
}

void ClientSession::Reply(const igtl::Message& message) {
  ReplyBytes(std::make_shared<const std::vector<std::uint8_t>>(igtl::Encode(message)));
}

// ---- reading ----

void ClientSession::ReadLoop() {
  igtl::StreamDecoder decoder(services_.options->max_body_size);
  std::vector<std::uint8_t> buffer(kReadChunk);
  const int fd = stream_->fd();
  while (!closing_.load()) {
    pollfd p{fd, POLLIN, 0};
    const int ready = ::poll(&p, 1, kPollMs);
    if (closing_.load()) return;
    if (ready <= 0) continue;
    const ssize_t n = ::recv(fd, buffer.data(), buffer.size(), MSG_DONTWAIT);
    if (n < 0 && (errno == EINTR || errno == EAGAIN || errno == EWOULDBLOCK)) continue;
    if (n <= 0) {
      std::string reason;
      if (n < 0) {
        reason = "connection lost: ";
        reason += std::strerror(errno);
      } else if (decoder.buffered() > 0) {
        reason = "closed by the client in the middle of a message (";
        reason += std::to_string(decoder.buffered());
        reason += " bytes of it received)";
      } else {
        reason = "closed by the client";
      }
      Disconnect(reason);
      return;
    }
    decoder.Feed(std::span(buffer.data(), static_cast<std::size_t>(n)));
    while (auto item = decoder.Next()) {
      if (const auto* error = std::get_if<igtl::StreamError>(&*item)) {
        Disconnect(StreamErrorReason(*error));
        return;
      }
      ++messages_received_;
      if (!Handle(std::get<igtl::Message>(*item))) return;
    }
  }
}

bool ClientSession::Handle(const igtl::Message& message) {
  if (!IsKnownType(message.type)) {
    std::string reason = "unknown message type '";
    reason += message.type;
    reason += '\'';
    Disconnect(reason);
    return false;
  }
  if (message.header_version == igtl::kHeaderVersion2 &&
      services_.options->config.header_version == IgtlHeaderVersion::kAuto &&
      header_version_.exchange(igtl::kHeaderVersion2) != igtl::kHeaderVersion2) {
    OSTNAV_LOG_INFO(Where(info_) << " speaks header version 2: sending version 2 with metadata");
  }
  const std::uint16_t version = header_version_.load();
  const std::uint64_t now = WireTimestamp(NowSeconds());
  try {
    if (message.type == igtl::kGetTransformType) {
      igtl::CheckQueryMessage(message);
      AnswerGetTransform(message);
    } else if (message.type == igtl::kGetStatusType) {
      igtl::CheckQueryMessage(message);
      igtl::Status status;
      if (services_.handlers->status) {
        status = services_.handlers->status();
      } else {
        status.text = "ostnav server";
      }
      Reply(igtl::MakeStatusMessage(message.device_name, status, now, version));
    } else if (message.type == igtl::kStartTrackingDataType) {
      const igtl::StartTrackingData start = igtl::ReadStartTrackingDataMessage(message);
      {
        std::lock_guard lock(mutex_);
        tracking_data_on_ = true;
        tracking_data_resolution_s_ = start.resolution_ms / 1000.0;
        last_tracking_data_s_ = -1e300;
      }
      Reply(igtl::MakeRtsTrackingDataMessage(message.device_name, igtl::kRtsSuccess, now, version));
    } else if (message.type == igtl::kStopTrackingDataType) {
      igtl::ReadStopTrackingDataMessage(message);
      {
        std::lock_guard lock(mutex_);
        tracking_data_on_ = false;
      }
      Reply(igtl::MakeRtsTrackingDataMessage(message.device_name, igtl::kRtsSuccess, now, version));
    } else if (message.type == igtl::kCommandType) {
      const igtl::Command command = igtl::ReadCommandMessage(message);
      Reply(CommandReply(message, command));
    } else if (message.type == igtl::kStringType) {
      const igtl::Text text = igtl::ReadStringMessage(message);
      OSTNAV_LOG_INFO(Where(info_)
                      << " STRING '" << message.device_name << "': " << text.bytes.substr(0, 200));
    }
    // Other known types (TRANSFORM, STATUS, RTS_, GET_ requests for what we do not serve) are
    // accepted and ignored.
  } catch (const igtl::ProtocolError& e) {
    Disconnect(e.what());
    return false;
  }
  return true;
}

igtl::Message ClientSession::CommandReply(const igtl::Message& message,
                                          const igtl::Command& command) {
  const std::uint16_t version = header_version_.load();
  const std::uint64_t now = WireTimestamp(NowSeconds());
  igtl::Command reply{command.id, command.name, igtl::kEncodingUsAscii, {}};
  if (!services_.handlers->command) {
    reply.text = FormatCommandReply(command.name, false, "this server takes no commands");
  } else {
    try {
      ClientInfo info = info_;
      info.header_version = version;
      reply.text = services_.handlers->command(info, message, command);
    } catch (const std::exception& e) {
      OSTNAV_LOG_WARNING(Where(info_) << " COMMAND '" << command.name << "' failed: " << e.what());
      reply.text = FormatCommandReply(command.name, false, e.what());
    }
  }
  if (!igtl::TextEncodingProblem(igtl::kEncodingUsAscii, reply.text).empty()) {
    reply.encoding = igtl::kEncodingUtf8;
  }
  try {
    return igtl::MakeCommandReplyMessage(message.device_name, reply, now, version);
  } catch (const igtl::ProtocolError& e) {
    // The handler's text cannot go on the wire (not UTF-8, too long): say so instead.
    reply.encoding = igtl::kEncodingUsAscii;
    std::string why = "the reply cannot be sent: ";
    why += e.what();
    reply.text = FormatCommandReply(command.name, false, why);
    return igtl::MakeCommandReplyMessage(message.device_name, reply, now, version);
  }
}

void ClientSession::AnswerGetTransform(const igtl::Message& message) {
  const std::shared_ptr<const PublishedFrame> last = services_.last_frame();
  PublishedFrame answer;
  if (last) {
    answer.sequence = last->sequence;
    answer.time_s = last->time_s;
    for (const PublishedTransform& t : last->transforms) {
      // The request's DEVICE_NAME holds at most 20 bytes: match the name as it is cut on the wire.
      if (message.device_name.empty() ||
          t.name.substr(0, igtl::kDeviceNameSize) == message.device_name) {
        answer.transforms.push_back(t);
      }
    }
  }
  if (answer.transforms.empty()) {
    igtl::Status status;
    status.code = igtl::StatusCode::kNotFound;
    status.error_name = "GET_TRANS";
    status.text = "no published transform named '";
    status.text += message.device_name;
    status.text += '\'';
    Reply(igtl::MakeStatusMessage(message.device_name, status, WireTimestamp(NowSeconds()),
                                  header_version_.load()));
    return;
  }
  const std::uint16_t version = header_version_.load();
  const bool any_ok = std::any_of(answer.transforms.begin(), answer.transforms.end(),
                                  [](const PublishedTransform& t) { return t.pose.ok(); });
  if (version == igtl::kHeaderVersion1 && !any_ok) {
    // Version 1 cannot say "not OK" in a TRANSFORM (see frame_encoding.h): say it in a STATUS.
    igtl::Status status;
    status.code = igtl::StatusCode::kNotReady;
    status.error_name = "GET_TRANS";
    status.text = answer.transforms.front().name;
    status.text += " is ";
    status.text += ToString(answer.transforms.front().pose.status);
    if (!answer.transforms.front().reason.empty()) {
      status.text += ": ";
      status.text += answer.transforms.front().reason;
    }
    Reply(
        igtl::MakeStatusMessage(message.device_name, status, WireTimestamp(NowSeconds()), version));
    return;
  }
  FrameEncoding encoding(answer);
  ReplyBytes(encoding.Transforms(version));
}

}  // namespace ostnav::server
