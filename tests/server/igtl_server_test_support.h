#pragma once
// Shared by the OpenIGTLink server tests: frames to publish, loopback servers and clients, and
// bounded waits (every wait has a timeout; none asserts on wall-clock time).

#include "core/clock.h"
#include "core/rigid_transform.h"
#include "igtl/connection.h"
#include "igtl/message.h"
#include "server/network/frame_encoding.h"
#include "server/network/igtl_server.h"
#include "server/published_frame.h"

#include <Eigen/Geometry>

#include <chrono>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

namespace ostnav::server::test {

// Polls `done` every millisecond for at most timeout_s; true if it became true.
inline bool WaitUntil(const std::function<bool()>& done, double timeout_s = 5.0) {
  const double deadline_s = NowSeconds() + timeout_s;
  while (!done()) {
    if (NowSeconds() > deadline_s) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

inline IgtlServerOptions LoopbackOptions() {
  IgtlServerOptions options;
  options.config.bind_address = "127.0.0.1";
  options.config.port = 0;  // any free port
  return options;
}

// A distinct rigid pose per (tool, frame): a translation in mm and a rotation about a tilted axis.
inline Rigid3 TestPose(int tool, std::uint64_t sequence) {
  const double s = static_cast<double>(sequence);
  Rigid3 pose = Rigid3::Identity();
  pose.translate(Eigen::Vector3d(10.0 * tool + 0.5 * s, -20.0 + tool, 150.0 - 0.25 * s));
  pose.rotate(Eigen::AngleAxisd(0.1 * tool + 0.01 * s, Eigen::Vector3d(1, 2, 3).normalized()));
  return pose;
}

inline PublishedTransform TestTransform(std::string name, const Rigid3& pose, PoseStatus status,
                                        double time_s) {
  PublishedTransform t;
  t.name = std::move(name);
  t.pose.transform = pose;
  t.pose.status = status;
  t.pose.timestamp_s = time_s;
  if (status != PoseStatus::kOk) t.reason = "not seen";
  return t;
}

// A frame of `names`, tool i at TestPose(i, sequence), every one OK except those in `missing`.
inline PublishedFrame TestFrame(std::uint64_t sequence, const std::vector<std::string>& names,
                                const std::vector<std::string>& missing = {}) {
  PublishedFrame frame;
  frame.sequence = sequence;
  frame.time_s = 1000.0 + 0.0025 * static_cast<double>(sequence);
  frame.trigger = "test";
  for (std::size_t i = 0; i < names.size(); ++i) {
    const bool is_missing = std::find(missing.begin(), missing.end(), names[i]) != missing.end();
    frame.transforms.push_back(TestTransform(names[i], TestPose(static_cast<int>(i), sequence),
                                             is_missing ? PoseStatus::kMissing : PoseStatus::kOk,
                                             frame.time_s - 0.001));
  }
  return frame;
}

// Receives until a message of `type` arrives (others are skipped), at most timeout_s.
inline std::optional<igtl::Message> ReceiveType(igtl::Connection& connection, std::string_view type,
                                                double timeout_s = 5.0) {
  const double deadline_s = NowSeconds() + timeout_s;
  while (NowSeconds() < deadline_s) {
    auto message = connection.Receive(std::max(0.0, deadline_s - NowSeconds()));
    if (message && message->type == type) return message;
  }
  return std::nullopt;
}

// The counters of client `id` (0 fields if it is unknown).
inline ClientCounters CountersOf(const IgtlServer& server, std::uint64_t id) {
  for (const ClientCounters& c : server.Clients()) {
    if (c.info.id == id) return c;
  }
  return {};
}

}  // namespace ostnav::server::test
