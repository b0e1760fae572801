#pragma once
// What the NDI driver tests share: the two real .rom tools, timing short enough for tests, and a
// thread-safe log of delivered frames that tests wait on with a bound.

#include "server/devices/ndi/ndi_tracker.h"
#include "sim/scenario.h"

#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

namespace ostnav::server {

inline std::vector<NdiToolDefinition> RealTools() {
  const std::filesystem::path dir = sim::NdiToolDefinitionsDir();
  return {{"Reference", ndi::LoadRomFile(dir / "8700339.rom")},
          {"Stylus", ndi::LoadRomFile(dir / "8700340.rom")}};
}

inline NdiTrackerTiming FastTiming() {
  NdiTrackerTiming timing;
  timing.command_timeout_s = 0.5;
  timing.poll_timeout_s = 0.2;
  timing.reset_timeout_s = 0.2;
  timing.tcp_connect_timeout_s = 0.3;
  timing.backoff_initial_s = 0.05;
  timing.backoff_max_s = 0.4;
  return timing;
}

// Collects every frame the driver delivers; tests wait on it with a bound.
class FrameLog {
 public:
  NdiFrameCallback Callback() {
    return [this](const std::vector<NdiToolMeasurement>& frame) {
      std::lock_guard<std::mutex> lock(mutex_);
      frames_.push_back(frame);
      cv_.notify_all();
    };
  }
  // Waits (at most timeout_s) until `done(frames)` holds; returns whether it did.
  template <typename Predicate>
  bool WaitFor(Predicate done, double timeout_s) {
    std::unique_lock<std::mutex> lock(mutex_);
    return cv_.wait_for(lock, std::chrono::duration<double>(timeout_s),
                        [&] { return done(frames_); });
  }
  std::vector<std::vector<NdiToolMeasurement>> frames() {
    std::lock_guard<std::mutex> lock(mutex_);
    return frames_;
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<std::vector<NdiToolMeasurement>> frames_;
};

using Frames = std::vector<std::vector<NdiToolMeasurement>>;

inline auto CountFrames(std::size_t n) {
  return [n](const Frames& frames) { return frames.size() >= n; };
}

inline const NdiToolMeasurement& Tool(const std::vector<NdiToolMeasurement>& frame,
                                      const std::string& name) {
  for (const NdiToolMeasurement& m : frame) {
    if (m.tool_name == name) return m;
  }
  throw std::runtime_error("no measurement for " + name);
}

}  // namespace ostnav::server
