#pragma once
// One command/reply exchange with an NDI tracker at a time, over any ByteStream (serial port,
// pseudo-terminal, TCP socket).
//
// Every command goes out in the CRC form ("TX:0801C19B\r"). Every reply is read whole (ASCII up
// to its CR, binary by the length in its header, ndi::CompleteReplyLength) within a timeout and
// CRC-checked before anything looks inside it; once a reply has begun, a silence of 50 ms ends it
// as truncated (a device sends a reply back to back). A reply with a bad CRC, or one cut short, is
// counted and dropped (ReplyDropped), never parsed into a pose; a reply that does not come is a
// ReplyTimeout; a peer that has gone is ConnectionClosed (core/byte_stream.h).
#include "core/byte_stream.h"
#include "ndi/decode_error.h"
#include "ndi/reply.h"

#include <atomic>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>

namespace ostnav::server {

// No (complete) reply within the timeout.
class ReplyTimeout : public IoError {
 public:
  using IoError::IoError;
};

// A reply arrived but was unusable (bad CRC, truncated, malformed) and was thrown away.
class ReplyDropped : public IoError {
 public:
  ReplyDropped(const std::string& message, ndi::DecodeError::Kind kind)
      : IoError(message), kind_(kind) {}
  ndi::DecodeError::Kind kind() const { return kind_; }

 private:
  ndi::DecodeError::Kind kind_;
};

// The device answered ERRORxx: what() names the command and the guide's meaning of the code.
class DeviceErrorReply : public std::runtime_error {
 public:
  DeviceErrorReply(const std::string& message, int code)
      : std::runtime_error(message), code_(code) {}
  int code() const { return code_; }

 private:
  int code_;
};

// Health of the link, readable from any thread while the driver runs.
struct LinkCounters {
  std::atomic<std::uint64_t> replies{0};        // complete replies with a good CRC
  std::atomic<std::uint64_t> bad_crc{0};        // dropped: CRC mismatch (ASCII or binary)
  std::atomic<std::uint64_t> truncated{0};      // dropped: cut short, or framing lost
  std::atomic<std::uint64_t> malformed{0};      // dropped: good CRC but not the expected format
  std::atomic<std::uint64_t> timeouts{0};       // no reply at all within the timeout
  std::atomic<std::uint64_t> device_errors{0};  // ERRORxx replies
};

class NdiConnection {
 public:
  // `counters` must outlive the connection (the driver keeps them across reconnects).
  NdiConnection(std::unique_ptr<ByteStream> stream, LinkCounters& counters);

  // Sends NAME:params+CRC and returns the reply text (CRC and CR removed) of an ASCII reply.
  // Throws DeviceErrorReply for ERRORxx, ReplyDropped, ReplyTimeout, ConnectionClosed.
  std::string Command(std::string_view name, std::string_view parameters, double timeout_s);

  // As Command, for a reply that must be OKAY or a WARNING (logged).
  void CommandOkay(std::string_view name, std::string_view parameters, double timeout_s);

  // Sends an already formatted command line (e.g. from ndi::PvwrCommands) and expects OKAY.
  void SendLineOkay(std::string_view line, std::string_view what, double timeout_s);

  // Sends NAME:params+CRC and returns the whole reply frame, ASCII or binary, unverified beyond
  // its framing (BX and TX decoders verify the CRCs; use CountDecodeError for their failures).
  std::string CommandFrame(std::string_view name, std::string_view parameters, double timeout_s);

  // Reads one unsolicited reply (RESET after a break). Throws as Command does.
  std::string ReadFrame(double timeout_s);

  // Counts a decode failure of a frame returned by CommandFrame and throws the matching
  // exception (ReplyDropped or DeviceErrorReply), naming `what`.
  [[noreturn]] void ThrowDecodeError(const ndi::DecodeError& error, std::string_view what);

  // Counts a reply that passed its CRC check (CommandFrame callers, after decoding).
  void CountGoodReply() { ++counters_.replies; }

  ByteStream& stream() { return *stream_; }

 private:
  std::string Exchange(std::string_view line, std::string_view what, double timeout_s);

  std::unique_ptr<ByteStream> stream_;
  LinkCounters& counters_;
  std::string pending_;  // bytes received after the last complete reply
};

}  // namespace ostnav::server
