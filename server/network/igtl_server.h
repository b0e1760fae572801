#pragma once
// The OpenIGTLink server: accepts clients on the configured address (127.0.0.1 by default) from
// the allow-list only, streams every published frame to every client, answers queries and hands
// COMMANDs to the control handler. Tracking never waits for a client.
//
//   IgtlServer server(options, handlers);
//   server.Start();                        // listening; server.port() is the bound port
//   server.Publish(frame);                 // from a FrameBus subscription: enqueue, never block
//   server.Stop();
//
// Per client (one reader and one writer thread each):
//  - header version: version 1 until the client sends a version-2 message, then version 2 with
//    metadata (IgtlHeaderVersion::kAuto), or always the configured one;
//  - each published transform goes out as a PlusServer-style TRANSFORM (igtl/plus_transform.h);
//    after STT_TDATA also TDATA at the requested resolution, until STP_TDATA;
//  - a bounded send queue: when it is full the oldest frames are dropped (counted); a client that
//    has not accepted a byte for stuck_client_timeout_s is disconnected;
//  - GET_TRANS answers the latest value of the named transform (every one if the name is empty),
//    GET_STATUS answers handlers.status(), COMMAND goes to handlers.command() and its reply goes
//    back as RTS_COMMAND with the same ID (an error reply when no handler is set), STT_TDATA
//    and STP_TDATA are answered by RTS_TDATA, STRING is logged, other known types are ignored;
//  - a version-1 client gets only the transforms that are OK (version 1 cannot carry a status,
//    so a MISSING pose would read as valid); version 2 gets every one with TransformStatus;
//  - malformed input (bad CRC, absurd body size, not a header, an unknown type) disconnects that
//    client with a log line; everyone else is served on.

#include "core/device_set_config.h"
#include "igtl/command_message.h"
#include "igtl/message.h"
#include "igtl/status_message.h"
#include "server/published_frame.h"

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace ostnav::server {

struct IgtlServerOptions {
  ServerConfig config;                     // bind address, port (0 = any free), allow-list, version
  std::size_t client_queue_frames = 64;    // per client; the oldest frames go first when full
  double stuck_client_timeout_s = 2.0;     // no byte accepted for this long: disconnect
  std::uint64_t max_body_size = 1u << 20;  // a larger BODY_SIZE is malformed input
};

struct ClientInfo {
  std::uint64_t id = 0;              // unique per connection, from 1
  std::string address;               // peer address ("127.0.0.1")
  int port = 0;                      // peer port
  std::uint16_t header_version = 1;  // what the client is sent now
};

struct ClientCounters {
  ClientInfo info;
  std::uint64_t frames_sent = 0;
  std::uint64_t frames_dropped = 0;  // dropped from a full queue
  std::uint64_t messages_received = 0;
  bool connected = true;
  std::string disconnect_reason;  // "stuck: no byte accepted for 2.0 s", "bad CRC", ...
};

struct IgtlServerHandlers {
  // A COMMAND from a client (header version 2, metadata intact); returns the reply's text
  // (the server sends it as RTS_COMMAND with the command's ID and name). Runs on the client's
  // reader thread; may take time (it does not hold up tracking or other clients).
  std::function<std::string(const ClientInfo&, const igtl::Message& command_message,
                            const igtl::Command& command)>
      command;
  // The answer to GET_STATUS (device health).
  std::function<igtl::Status()> status;
};

class IgtlServer {
 public:
  // Throws IoError if the address cannot be bound.
  IgtlServer(IgtlServerOptions options, IgtlServerHandlers handlers);
  ~IgtlServer();  // Stop()
  IgtlServer(const IgtlServer&) = delete;
  IgtlServer& operator=(const IgtlServer&) = delete;

  void Start();
  void Stop();  // disconnects every client; safe to call twice
  int port() const;

  // Queues the frame for every connected client and returns at once.
  void Publish(const PublishedFrame& frame);
  // Queues one message (a STRING notice, a STATUS) for every connected client, in each client's
  // header version (metadata and message ID left out for version-1 clients); never dropped for
  // frames. Throws igtl::ProtocolError if the message cannot be encoded.
  void Broadcast(const igtl::Message& message);

  // Every client seen since Start, connected or not (for tests, logs and GET_STATUS).
  std::vector<ClientCounters> Clients() const;
  std::size_t connected_clients() const;
  std::uint64_t refused_connections() const;  // not on the allow-list

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ostnav::server
