#pragma once
// The one place published frames go: the tracking server publishes, any number of consumers
// (OpenIGTLink clients, the recorder, calibration captures) subscribe and unsubscribe at any
// time from any thread.
//
//   FrameBus bus;
//   FrameBus::Subscription sub = bus.Subscribe([](const PublishedFrame& f) { ... });
//   bus.Publish(frame);   // calls every subscriber, on the publisher's thread
//   // sub's destructor unsubscribes, and waits if its callback is running right now
//
// Subscribers run on the publishing (device) thread: they must be quick and must not throw
// (a throwing subscriber is logged and kept), and must not Subscribe or Unsubscribe (that would
// deadlock). Work that can block (sockets, disk) belongs on the subscriber's own thread, fed by a
// bounded queue.

#include "server/published_frame.h"

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>

namespace ostnav::server {

using FrameCallback = std::function<void(const PublishedFrame&)>;

class FrameBus {
 public:
  class Subscription {
   public:
    Subscription() = default;
    ~Subscription() { Reset(); }
    Subscription(Subscription&& other) noexcept;
    Subscription& operator=(Subscription&& other) noexcept;
    Subscription(const Subscription&) = delete;
    Subscription& operator=(const Subscription&) = delete;
    // Unsubscribes now (waiting for a running callback to return). Safe to call twice.
    void Reset();

   private:
    friend class FrameBus;
    Subscription(FrameBus* bus, std::uint64_t id) : bus_(bus), id_(id) {}
    FrameBus* bus_ = nullptr;
    std::uint64_t id_ = 0;
  };

  FrameBus() = default;
  FrameBus(const FrameBus&) = delete;
  FrameBus& operator=(const FrameBus&) = delete;

  // The bus must outlive the subscription.
  [[nodiscard]] Subscription Subscribe(FrameCallback callback);
  // Calls every subscriber in subscription order. Frames from several threads are serialized.
  void Publish(const PublishedFrame& frame);
  // The last frame published (sequence 0 and no transforms before the first).
  PublishedFrame Last() const;
  std::size_t subscribers();

 private:
  void Unsubscribe(std::uint64_t id);

  std::mutex publish_mutex_;  // held while callbacks run: serializes Publish and (un)subscribing
  std::map<std::uint64_t, FrameCallback> callbacks_;
  std::uint64_t next_id_ = 1;
  mutable std::mutex last_mutex_;
  PublishedFrame last_;
};

}  // namespace ostnav::server
