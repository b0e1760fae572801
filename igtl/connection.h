#pragma once
// A blocking OpenIGTLink connection over a ByteStream (a TCP socket from core/tcp.h, or any other
// stream): whole messages out, whole messages in.
//
//   igtl::Connection connection = igtl::Connection::Connect("127.0.0.1", 18944, 1.0);
//   connection.Send(MakeQueryMessage("GET_STATUS", "", 0, kHeaderVersion2));
//   while (auto message = connection.Receive(0.1)) Handle(*message);
//
// One thread may Send while another Receives (Send is serialized internally; Receive must be
// called from one thread at a time). Errors are exceptions whose message names the peer
// ("tcp 127.0.0.1:18944: ..."):
//  - ConnectionClosed (core/byte_stream.h) when the peer has gone;
//  - IoError for other socket failures;
//  - ProtocolError (igtl/protocol_error.h) when the peer sends bytes that are not OpenIGTLink
//    (not a header, a BODY_SIZE above the limit, a bad CRC, bad v3 framing). After such an error
//    the connection cannot be trusted: close it.
// Creating a Connection makes the process ignore SIGPIPE (once), so that writing to a peer that
// has gone is a ConnectionClosed exception and not the end of the program.

#include "core/byte_stream.h"
#include "igtl/message.h"
#include "igtl/stream_decoder.h"

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>

namespace ostnav::igtl {

class Connection {
 public:
  explicit Connection(std::unique_ptr<ByteStream> stream,
                      std::uint64_t max_body_size = kDefaultMaxBodySize);
  // TcpConnect with TCP_NODELAY. Throws IoError naming host:port and the reason.
  static Connection Connect(const std::string& host, int port, double timeout_s,
                            std::uint64_t max_body_size = kDefaultMaxBodySize);

  Connection(Connection&&) noexcept;
  Connection& operator=(Connection&&) noexcept;
  ~Connection();

  // Encodes and writes the whole message. Throws ProtocolError if the message cannot be encoded,
  // ConnectionClosed or IoError if it cannot be written.
  void Send(const Message& message);
  // Writes bytes that are already encoded messages (a server sharing one encoding between
  // clients).
  void SendEncoded(std::span<const std::uint8_t> bytes);

  // The next complete message, waiting at most timeout_s for it (0: only what has arrived);
  // nullopt if none is complete by then. Every type comes out, known or not; the typed readers
  // (transform_message.h, ...) are applied by the caller.
  std::optional<Message> Receive(double timeout_s);

  // "tcp 127.0.0.1:18944": for log lines.
  const std::string& peer() const { return peer_; }
  // Bytes of a message received in part (non-zero when the peer went away mid-message).
  std::size_t buffered_bytes() const;

 private:
  std::unique_ptr<ByteStream> stream_;
  std::string peer_;
  std::unique_ptr<std::mutex> send_mutex_;  // in a pointer so the connection can move
  StreamDecoder decoder_;
  std::string read_buffer_;
};

}  // namespace ostnav::igtl
