#pragma once
// A client's bounded send queue: the OpenIGTLink server's publishing thread pushes encoded
// frames (shared between every client that speaks the same header version), the client's writer
// thread pops them. Pushing never blocks: when the queue holds max_frames frames, the oldest
// frame is dropped (and counted) to make room, so a slow client loses old poses, not new ones.
// Replies (to GET_TRANS, GET_STATUS, COMMAND, ...) are never dropped for frames; they have a
// bound of their own (kMaxReplies) beyond which new replies are dropped and counted.

#include <array>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <vector>

namespace ostnav::server {

using SharedBytes = std::shared_ptr<const std::vector<std::uint8_t>>;

// Wire bytes of one or two whole messages sent back to back (a frame's TRANSFORMs, then its
// TDATA when the client streams TDATA).
struct SendItem {
  std::array<SharedBytes, 2> parts;
  bool frame = false;          // a published frame (droppable), or a reply
  std::uint64_t sequence = 0;  // the frame's sequence number (0 for replies)
};

class SendQueue {
 public:
  static constexpr std::size_t kMaxReplies = 256;

  explicit SendQueue(std::size_t max_frames);

  // Queues a frame; returns false if an older frame was dropped to make room (or, once closed,
  // the frame itself).
  bool PushFrame(SendItem item);
  // Queues a reply; returns false if it was dropped (too many replies waiting, or closed).
  bool PushReply(SendItem item);

  // The oldest item, waiting at most timeout_s; nullopt on timeout or once closed.
  std::optional<SendItem> Pop(double timeout_s);
  // Wakes the writer; later pushes are dropped.
  void Close();

  std::uint64_t frames_dropped() const;
  std::uint64_t replies_dropped() const;

 private:
  const std::size_t max_frames_;
  mutable std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<SendItem> items_;
  std::size_t frames_ = 0;   // frames among items_
  std::size_t replies_ = 0;  // replies among items_
  std::uint64_t frames_dropped_ = 0;
  std::uint64_t replies_dropped_ = 0;
  bool closed_ = false;
};

}  // namespace ostnav::server
