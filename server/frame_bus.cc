#include "server/frame_bus.h"

#include "core/logging.h"

#include <exception>
#include <utility>

namespace ostnav::server {

const PublishedTransform* PublishedFrame::Find(const std::string& name) const {
  for (const PublishedTransform& transform : transforms) {
    if (transform.name == name) return &transform;
  }
  return nullptr;
}

FrameBus::Subscription::Subscription(Subscription&& other) noexcept
    : bus_(std::exchange(other.bus_, nullptr)), id_(std::exchange(other.id_, 0)) {}

FrameBus::Subscription& FrameBus::Subscription::operator=(Subscription&& other) noexcept {
  if (this != &other) {
    Reset();
    bus_ = std::exchange(other.bus_, nullptr);
    id_ = std::exchange(other.id_, 0);
  }
  return *this;
}

void FrameBus::Subscription::Reset() {
  if (bus_ != nullptr) bus_->Unsubscribe(id_);
  bus_ = nullptr;
  id_ = 0;
}

FrameBus::Subscription FrameBus::Subscribe(FrameCallback callback) {
  std::lock_guard lock(publish_mutex_);
  const std::uint64_t id = next_id_++;
  callbacks_.emplace(id, std::move(callback));
  return Subscription(this, id);
}

void FrameBus::Unsubscribe(std::uint64_t id) {
  std::lock_guard lock(publish_mutex_);
  callbacks_.erase(id);
}

void FrameBus::Publish(const PublishedFrame& frame) {
  std::lock_guard lock(publish_mutex_);
  {
    std::lock_guard last_lock(last_mutex_);
    last_ = frame;
  }
  for (auto& [id, callback] : callbacks_) {
    try {
      callback(frame);
    } catch (const std::exception& error) {
      OSTNAV_LOG_ERROR("frame subscriber " << id << " threw on frame " << frame.sequence << ": "
                                           << error.what());
    }
  }
}

PublishedFrame FrameBus::Last() const {
  std::lock_guard lock(last_mutex_);
  return last_;
}

std::size_t FrameBus::subscribers() {
  std::lock_guard lock(publish_mutex_);
  return callbacks_.size();
}

}  // namespace ostnav::server
