#include "server/frame_bus.h"

#include <gtest/gtest.h>

#include <atomic>
#include <memory>
#include <stdexcept>
#include <thread>
#include <vector>

namespace ostnav::server {
namespace {

PublishedFrame FrameNumber(std::uint64_t sequence) {
  PublishedFrame frame;
  frame.sequence = sequence;
  frame.transforms.push_back({"StylusToTracker", TimedPose{}, "never updated"});
  return frame;
}

TEST(FrameBus, EverySubscriberSeesEveryFrameInOrder) {
  FrameBus bus;
  std::vector<std::uint64_t> first, second;
  FrameBus::Subscription a =
      bus.Subscribe([&](const PublishedFrame& f) { first.push_back(f.sequence); });
  FrameBus::Subscription b =
      bus.Subscribe([&](const PublishedFrame& f) { second.push_back(f.sequence); });
  for (std::uint64_t i = 1; i <= 5; ++i) bus.Publish(FrameNumber(i));
  EXPECT_EQ(first, (std::vector<std::uint64_t>{1, 2, 3, 4, 5}));
  EXPECT_EQ(second, first);
  EXPECT_EQ(bus.Last().sequence, 5u);
  ASSERT_NE(bus.Last().Find("StylusToTracker"), nullptr);
  EXPECT_EQ(bus.Last().Find("StylusToTracker")->reason, "never updated");
  EXPECT_EQ(bus.Last().Find("ReferenceToTracker"), nullptr);
}

TEST(FrameBus, ResetAndDestructionUnsubscribe) {
  FrameBus bus;
  int calls = 0;
  {
    FrameBus::Subscription sub = bus.Subscribe([&](const PublishedFrame&) { ++calls; });
    bus.Publish(FrameNumber(1));
    EXPECT_EQ(bus.subscribers(), 1u);
  }
  bus.Publish(FrameNumber(2));
  EXPECT_EQ(calls, 1);
  EXPECT_EQ(bus.subscribers(), 0u);

  FrameBus::Subscription moved;
  {
    FrameBus::Subscription sub = bus.Subscribe([&](const PublishedFrame&) { ++calls; });
    moved = std::move(sub);  // the moved-from one must not unsubscribe
  }
  bus.Publish(FrameNumber(3));
  EXPECT_EQ(calls, 2);
  moved.Reset();
  moved.Reset();  // twice is harmless
  bus.Publish(FrameNumber(4));
  EXPECT_EQ(calls, 2);
}

TEST(FrameBus, AThrowingSubscriberDoesNotStopTheOthers) {
  FrameBus bus;
  int calls = 0;
  FrameBus::Subscription bad =
      bus.Subscribe([](const PublishedFrame&) { throw std::runtime_error("disk full"); });
  FrameBus::Subscription good = bus.Subscribe([&](const PublishedFrame&) { ++calls; });
  bus.Publish(FrameNumber(1));
  bus.Publish(FrameNumber(2));
  EXPECT_EQ(calls, 2);
}

// Two publishers and a subscriber coming and going: frames are serialized (the callback never
// runs twice at once) and an unsubscribed callback is never called after Reset returns.
TEST(FrameBus, ConcurrentPublishersAreSerialized) {
  FrameBus bus;
  std::atomic<int> inside{0}, overlaps{0}, total{0};
  FrameBus::Subscription sub = bus.Subscribe([&](const PublishedFrame&) {
    if (inside.fetch_add(1) != 0) overlaps.fetch_add(1);
    total.fetch_add(1);
    inside.fetch_sub(1);
  });
  std::atomic<int> late_calls{0};
  std::vector<std::thread> publishers;
  for (int t = 0; t < 2; ++t) {
    publishers.emplace_back([&] {
      for (int i = 0; i < 2000; ++i) bus.Publish(FrameNumber(i));
    });
  }
  std::thread churn([&] {
    for (int i = 0; i < 200; ++i) {
      auto gone = std::make_shared<std::atomic<bool>>(false);
      FrameBus::Subscription temporary = bus.Subscribe([&, gone](const PublishedFrame&) {
        if (*gone) late_calls.fetch_add(1);  // called after Reset returned
      });
      std::this_thread::yield();
      temporary.Reset();
      *gone = true;
    }
  });
  for (auto& p : publishers) p.join();
  churn.join();
  bus.Publish(FrameNumber(0));
  EXPECT_EQ(overlaps.load(), 0);
  EXPECT_EQ(total.load(), 4001);
  EXPECT_EQ(late_calls.load(), 0);
}

}  // namespace
}  // namespace ostnav::server
