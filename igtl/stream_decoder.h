#pragma once
// Incremental decoding of an OpenIGTLink byte stream: feed the bytes as a socket delivers them,
// in any chunks, and take complete messages out.
//
//   StreamDecoder decoder;
//   decoder.Feed(received);                      // any number of bytes
//   while (auto item = decoder.Next()) {
//     if (auto* message = std::get_if<Message>(&*item)) Handle(*message);
//     else if (std::get<StreamError>(*item).fatal) CloseConnection();
//   }
//
// Every message type comes out, known or not: the typed decoders are applied by the receiver.
// The decoder never trusts a size before checking it: a BODY_SIZE above the limit is an error
// before any byte of the body is awaited, and memory grows only with bytes actually received.

#include "igtl/message.h"

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <variant>
#include <vector>

namespace ostnav::igtl {

inline constexpr std::uint64_t kDefaultMaxBodySize = 16 * 1024 * 1024;

struct StreamError {
  enum class Kind {
    kNotAHeader,    // the bytes where a header should start are not one (fatal)
    kBodyTooLarge,  // BODY_SIZE above the limit (fatal: such a body is not awaited)
    kBadCrc,        // the body's CRC64 does not match (the message is skipped)
    kBadFraming,    // the v3 extended header or metadata do not add up (the message is skipped)
  };
  Kind kind;
  // True when the stream cannot be followed any further (the connection should be closed); the
  // decoder then returns this error on every Next() and ignores further bytes.
  bool fatal;
  std::uint64_t stream_offset;  // where the offending message starts, counted from the first byte
  std::string message;          // what and where, for the log
};

using StreamItem = std::variant<Message, StreamError>;

class StreamDecoder {
 public:
  explicit StreamDecoder(std::uint64_t max_body_size = kDefaultMaxBodySize);

  // Appends received bytes. Ignored once the decoder has failed.
  void Feed(std::span<const std::uint8_t> bytes);

  // The next complete message or error, or nullopt if more bytes are needed.
  std::optional<StreamItem> Next();

  bool failed() const { return fatal_error_.has_value(); }
  // Bytes received but not yet returned as part of a message.
  std::size_t buffered() const { return buffer_.size() - head_; }

 private:
  StreamError Fail(StreamError::Kind kind, std::string message);
  void Consume(std::size_t bytes);

  std::uint64_t max_body_size_;
  std::vector<std::uint8_t> buffer_;
  std::size_t head_ = 0;           // first unconsumed byte in buffer_
  std::uint64_t consumed_ = 0;     // stream offset of buffer_[head_]
  std::optional<Header> pending_;  // header of the message whose body is awaited
  std::optional<StreamError> fatal_error_;
};

}  // namespace ostnav::igtl
