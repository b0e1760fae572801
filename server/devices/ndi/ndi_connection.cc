#include "server/devices/ndi/ndi_connection.h"

#include "core/logging.h"
#include "ndi/command.h"

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <span>

namespace ostnav::server {
namespace {

constexpr double kInterByteTimeoutS = 0.05;

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

std::span<const std::uint8_t> Bytes(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

}  // namespace

NdiConnection::NdiConnection(std::unique_ptr<ByteStream> stream, LinkCounters& counters)
    : stream_(std::move(stream)), counters_(counters) {}

std::string NdiConnection::Command(std::string_view name, std::string_view parameters,
                                   double timeout_s) {
  const std::string frame = CommandFrame(name, parameters, timeout_s);
  const ndi::Result<ndi::AsciiReply> reply = ndi::DecodeAsciiReply(frame);
  if (!reply) ThrowDecodeError(reply.error(), name);
  CountGoodReply();
  return std::string(reply->text);
}

void NdiConnection::CommandOkay(std::string_view name, std::string_view parameters,
                                double timeout_s) {
  const std::string frame = CommandFrame(name, parameters, timeout_s);
  const ndi::Result<ndi::AsciiReply> reply = ndi::DecodeOkayReply(frame);
  if (!reply) ThrowDecodeError(reply.error(), name);
  CountGoodReply();
  if (reply->word == ndi::ReplyWord::kWarning) {
    OSTNAV_LOG_WARNING("NDI " << name << " " << parameters << ": " << reply->text << " ("
                              << ndi::DeviceWarningDescription(reply->warning_code) << ")");
  }
}

void NdiConnection::SendLineOkay(std::string_view line, std::string_view what, double timeout_s) {
  const std::string frame = Exchange(line, what, timeout_s);
  const ndi::Result<ndi::AsciiReply> reply = ndi::DecodeOkayReply(frame);
  if (!reply) ThrowDecodeError(reply.error(), what);
  CountGoodReply();
}

std::string NdiConnection::CommandFrame(std::string_view name, std::string_view parameters,
                                        double timeout_s) {
  std::string what(name);
  return Exchange(ndi::FormatCommand(name, parameters, ndi::CommandForm::kWithCrc), what,
                  timeout_s);
}

std::string NdiConnection::Exchange(std::string_view line, std::string_view what,
                                    double timeout_s) {
  // Whatever arrived unasked (the rest of a reply we gave up on) would be taken for this
  // command's reply: throw it away first, as ndicapi does.
  stream_->DiscardInput();
  pending_.clear();
  stream_->Write(line);
  try {
    return ReadFrame(timeout_s);
  } catch (const ReplyTimeout&) {
    throw ReplyTimeout("no reply to " + std::string(what) + " within " + std::to_string(timeout_s) +
                       " s from " + stream_->Describe());
  }
}

std::string NdiConnection::ReadFrame(double timeout_s) {
  const auto start = std::chrono::steady_clock::now();
  while (true) {
    if (!pending_.empty()) {
      const ndi::Result<std::size_t> length = ndi::CompleteReplyLength(Bytes(pending_));
      if (!length) {
        // The stream lost its framing (a binary header with a bad CRC, a stray C4): nothing in
        // the buffer can be trusted.
        pending_.clear();
        stream_->DiscardInput();
        ThrowDecodeError(length.error(), "reply header");
      }
      if (*length > 0) {
        std::string frame = pending_.substr(0, *length);
        pending_.erase(0, *length);
        return frame;
      }
    }
    const double remaining_s = timeout_s - SecondsSince(start);
    if (remaining_s <= 0) break;
    // Once a reply has begun, its bytes follow back to back (even at 9600 baud, about 1 ms
    // apart): a silence of kInterByteTimeoutS means the rest is not coming.
    const bool begun = !pending_.empty();
    const double wait_s = begun ? std::min(remaining_s, kInterByteTimeoutS) : remaining_s;
    if (stream_->Read(pending_, 4096, wait_s) == 0 && begun) break;
  }
  if (!pending_.empty()) {
    const std::size_t received = pending_.size();
    pending_.clear();
    ThrowDecodeError(ndi::Truncated("reply cut short: " + std::to_string(received) +
                                    " bytes and no end within " + std::to_string(timeout_s) + " s"),
                     "reply");
  }
  ++counters_.timeouts;
  throw ReplyTimeout("no reply within " + std::to_string(timeout_s) + " s from " +
                     stream_->Describe());
}

void NdiConnection::ThrowDecodeError(const ndi::DecodeError& error, std::string_view what) {
  std::string message(what);
  message += ": ";
  message += error.message;
  switch (error.kind) {
    case ndi::DecodeError::Kind::kDeviceError:
      ++counters_.replies;  // a well-formed reply, CRC checked
      ++counters_.device_errors;
      throw DeviceErrorReply(message, error.device_code);
    case ndi::DecodeError::Kind::kBadCrc:
      ++counters_.bad_crc;
      break;
    case ndi::DecodeError::Kind::kTruncated:
      ++counters_.truncated;
      break;
    case ndi::DecodeError::Kind::kMalformed:
    case ndi::DecodeError::Kind::kUnsupported:
      ++counters_.malformed;
      break;
  }
  throw ReplyDropped(message, error.kind);
}

}  // namespace ostnav::server
