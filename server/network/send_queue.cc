#include "server/network/send_queue.h"

#include <algorithm>
#include <chrono>

namespace ostnav::server {

SendQueue::SendQueue(std::size_t max_frames) : max_frames_(std::max<std::size_t>(1, max_frames)) {}

bool SendQueue::PushFrame(SendItem item) {
  item.frame = true;
  bool dropped_none = true;
  {
    std::lock_guard lock(mutex_);
    if (closed_) {
      ++frames_dropped_;
      return false;
    }
    if (frames_ >= max_frames_) {
      // The oldest frame goes; replies keep their place.
      const auto oldest =
          std::find_if(items_.begin(), items_.end(), [](const SendItem& i) { return i.frame; });
      items_.erase(oldest);
      --frames_;
      ++frames_dropped_;
      dropped_none = false;
    }
    items_.push_back(std::move(item));
    ++frames_;
  }
  ready_.notify_one();
  return dropped_none;
}

bool SendQueue::PushReply(SendItem item) {
  item.frame = false;
  {
    std::lock_guard lock(mutex_);
    if (closed_ || replies_ >= kMaxReplies) {
      ++replies_dropped_;
      return false;
    }
    items_.push_back(std::move(item));
    ++replies_;
  }
  ready_.notify_one();
  return true;
}

std::optional<SendItem> SendQueue::Pop(double timeout_s) {
  std::unique_lock lock(mutex_);
  ready_.wait_for(lock, std::chrono::duration<double>(timeout_s),
                  [&] { return closed_ || !items_.empty(); });
  if (closed_ || items_.empty()) return std::nullopt;
  SendItem item = std::move(items_.front());
  items_.pop_front();
  --(item.frame ? frames_ : replies_);
  return item;
}

void SendQueue::Close() {
  {
    std::lock_guard lock(mutex_);
    closed_ = true;
  }
  ready_.notify_all();
}

std::uint64_t SendQueue::frames_dropped() const {
  std::lock_guard lock(mutex_);
  return frames_dropped_;
}

std::uint64_t SendQueue::replies_dropped() const {
  std::lock_guard lock(mutex_);
  return replies_dropped_;
}

}  // namespace ostnav::server
