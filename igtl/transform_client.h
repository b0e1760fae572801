#pragma once
// The OpenIGTLink client that the HMD client and the tools use: it keeps a connection to a
// server (reconnecting with a backoff when the server goes away or restarts) and keeps the
// latest transform received under each name.
//
//   igtl::TransformClient client({.host = "127.0.0.1", .port = 18944});
//   ...
//   if (auto latest = client.Latest("StylusTipToReference");
//       latest && latest->StatusAt(NowSeconds(), 0.1) == PoseStatus::kOk) Draw(latest->transform);
//
//   auto reply = client.SendCommand({.id = 7, .name = "StartRecording", .text = "<Command .../>"},
//                                   2.0);   // the RTS_COMMAND with ID 7, or nullopt
//
// One background thread connects, receives and reconnects; every method may be called from any
// thread. With request_header_version_2 (the default) the client sends a header-version-2
// GET_STATUS as soon as it connects, so a PlusServer-style server (ostnav-server) answers with
// version-2 messages whose metadata carry each transform's status (TransformStatus); without it
// the server sends version 1 and every transform reads as OK (version 1 cannot say otherwise).
//
// After a disconnect the latest values stay readable (their receive times tell their age) but
// connected() is false; use StatusAt() so that an old pose never reads as OK.

#include "core/pose_status.h"
#include "igtl/command_message.h"
#include "igtl/message.h"
#include "igtl/plus_transform.h"
#include "igtl/status_message.h"
#include "igtl/stream_decoder.h"

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace ostnav::igtl {

struct TransformClientOptions {
  std::string host = "127.0.0.1";
  int port = 18944;
  bool request_header_version_2 = true;  // send a v2 GET_STATUS first (see above)
  double connect_timeout_s = 1.0;
  double reconnect_initial_s = 0.05;  // first wait after a failure; doubles up to the maximum
  double reconnect_max_s = 1.0;
  std::uint64_t max_body_size = kDefaultMaxBodySize;
  // Called on the client's thread for every message received (after the client has handled
  // it), for callers that want more than the latest transforms. Must be quick; must not call
  // Stop() or the destructor.
  std::function<void(const Message&)> on_message = nullptr;
};

struct LatestTransform {
  ReceivedTransform transform;  // name (full, from metadata when sent), matrix, status, timestamp
  double received_s = 0;        // process clock (core/clock.h) when it arrived
  std::uint64_t count = 0;      // TRANSFORMs received under this name since the client started

  // The status, or kMissing if it arrived more than max_age_s before now_s (process clock).
  PoseStatus StatusAt(double now_s, double max_age_s) const {
    return now_s - received_s > max_age_s ? PoseStatus::kMissing : transform.status;
  }
};

class TransformClient {
 public:
  // Starts the background thread at once (it keeps trying to connect until stopped).
  explicit TransformClient(TransformClientOptions options);
  ~TransformClient();  // Stop()
  TransformClient(const TransformClient&) = delete;
  TransformClient& operator=(const TransformClient&) = delete;

  // Closes the connection and stops reconnecting. Safe to call twice.
  void Stop();

  bool connected() const;
  // How many times a connection has been made (1 after the first; more after reconnects).
  std::uint64_t connections() const;
  // Waits until connected (at most timeout_s); returns connected().
  bool WaitConnected(double timeout_s) const;

  // The latest TRANSFORM received under `name` (the full name), or nullopt if none yet.
  std::optional<LatestTransform> Latest(const std::string& name) const;
  // Waits (at most timeout_s) until more than `after_count` TRANSFORMs have arrived under `name`;
  // returns the latest then, or nullopt on timeout.
  std::optional<LatestTransform> WaitForTransform(const std::string& name,
                                                  std::uint64_t after_count,
                                                  double timeout_s) const;
  // Every name received so far, sorted.
  std::vector<std::string> Names() const;
  // The latest STATUS received (the answer to GET_STATUS), or nullopt.
  std::optional<Status> LatestStatus() const;

  // Sends a message now. Returns false if not connected or the write failed (the connection is
  // then dropped and re-made). Throws ProtocolError if the message cannot be encoded.
  bool Send(const Message& message);
  // Sends `command` as a header-version-2 COMMAND and waits at most timeout_s for the
  // RTS_COMMAND with the same ID; nullopt if it was not sent or no reply came in time.
  std::optional<Command> SendCommand(const Command& command, double timeout_s);
  // The same with `metadata` in the COMMAND's header (e.g. ostnav-server's "ControlSecret").
  std::optional<Command> SendCommand(const Command& command, double timeout_s,
                                     const Metadata& metadata);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ostnav::igtl
