#pragma once
// One connected OpenIGTLink client of the IgtlServer (server/network/igtl_server.h): its socket,
// its bounded send queue, and its two threads.
//  - The reader decodes what the client sends (igtl/stream_decoder.h), answers queries by
//    queueing replies, hands COMMANDs to the command handler, and disconnects the client on
//    malformed input (not a header, a body above the limit, a bad CRC, bad framing, an unknown
//    type, a body its type cannot decode).
//  - The writer sends queued items with non-blocking sends; when the client has not accepted a
//    byte for stuck_client_timeout_s it disconnects the client.
// The first disconnect reason is kept; the socket is shut down so that both threads end, and it
// is closed when the session is destroyed (after Join), so its descriptor cannot be reused while
// a thread still holds it.

#include "core/byte_stream.h"
#include "server/network/igtl_server.h"
#include "server/network/send_queue.h"

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

namespace ostnav::server {

// What a session needs from its server.
struct SessionServices {
  const IgtlServerOptions* options = nullptr;
  const IgtlServerHandlers* handlers = nullptr;
  // The last frame published (nullptr before the first), for GET_TRANS.
  std::function<std::shared_ptr<const PublishedFrame>()> last_frame;
};

class ClientSession {
 public:
  ClientSession(ClientInfo info, std::unique_ptr<FdStream> stream, SessionServices services);
  ~ClientSession();  // Disconnect("server stopping") and Join()
  ClientSession(const ClientSession&) = delete;
  ClientSession& operator=(const ClientSession&) = delete;

  void Start();  // starts the reader and writer threads

  // For the publishing thread (all cheap, none blocks on the socket):
  std::uint16_t header_version() const { return header_version_.load(); }
  bool connected() const { return !closing_.load(); }
  // True if the client streams TDATA and its resolution allows one for a frame computed at
  // frame_time_s (then the next one is counted from there). Frame times, not the wall clock, so
  // that the rate follows the frames.
  bool TrackingDataDue(double frame_time_s);
  void PushFrame(SendItem item) { queue_.PushFrame(std::move(item)); }
  void PushMessage(SharedBytes bytes) { ReplyBytes(std::move(bytes)); }

  // Ends the connection (the first reason is kept). Safe from any thread, any number of times.
  void Disconnect(const std::string& reason);
  // Both threads have ended (the session can be joined without waiting).
  bool finished() const { return threads_running_.load() == 0; }
  void Join();

  ClientCounters Counters() const;

 private:
  void ReadLoop();
  void WriteLoop();
  // Sends every byte; false (after Disconnect) if the client is stuck or gone.
  bool SendAll(const std::vector<std::uint8_t>& bytes);
  // Handles one message; false if it disconnected the client.
  bool Handle(const igtl::Message& message);
  void Reply(const igtl::Message& message);
  void ReplyBytes(SharedBytes bytes);
  igtl::Message CommandReply(const igtl::Message& message, const igtl::Command& command);
  void AnswerGetTransform(const igtl::Message& message);

  ClientInfo info_;
  std::unique_ptr<FdStream> stream_;
  SessionServices services_;
  SendQueue queue_;
  std::atomic<std::uint16_t> header_version_;
  std::atomic<bool> closing_{false};
  std::atomic<int> threads_running_{0};
  std::atomic<std::uint64_t> frames_sent_{0};
  std::atomic<std::uint64_t> messages_received_{0};

  mutable std::mutex mutex_;  // guards the members below
  std::string disconnect_reason_;
  bool tracking_data_on_ = false;
  double tracking_data_resolution_s_ = 0;
  double last_tracking_data_s_ = -1e300;

  std::thread reader_;
  std::thread writer_;
};

}  // namespace ostnav::server
