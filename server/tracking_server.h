#pragma once
// The tracking server's core: the devices of a device set, the transform repository they feed,
// and the frames it publishes. Everything the clients, the recorder and the calibration captures
// see comes out of bus() as PublishedFrames (server/published_frame.h).
//
//   TrackingServer server(LoadDeviceSetConfig("configs/demo.json"));  // checks, loads, refuses
//   FrameBus::Subscription sub = server.bus().Subscribe(on_frame);
//   server.Start();   // devices (and their simulators) start; frames flow
//   server.Stop();    // devices stop (every transform MISSING in the last frame)
//
// At construction: every device is made (server/devices/device_factory.h), the calibration files
// are loaded into the repository (TransformRepository::LoadStatic), every device's live
// transforms go through the fusion point (server/fusion.h: a transform of one device passes
// through; the config's "fusion" outputs are fused from their sources, whose calibration paths
// are checked), the outputs are declared live, and every published transform, and every input
// of B2, is checked to have a path in the frame graph. Any problem throws TrackingServerError
// naming the config file, the field and the reason (for a missing path: the transform and the
// frames it could not connect).
//
// Per device frame (on the device's thread): every sample goes through the fusion point into
// the repository as its output (a sample
// the repository refuses, say a time that goes back, is counted and logged and its transform
// marked MISSING, never left OK), then every published transform is computed with
// repository.Get(name, now) and the frame is published. B2 (calibration/hmd_compensation.h),
// when the config has an "hmd" section, follows the publish list as a transform of its own.
//
// A watchdog thread publishes a frame (trigger "watchdog") whenever none was published for the
// shortest validity window, so a lost or stalled device shows MISSING within that window even
// when it delivers nothing at all.

#include "core/device_set_config.h"
#include "core/transform_repository.h"
#include "server/devices/device.h"
#include "server/devices/device_factory.h"
#include "server/frame_bus.h"
#include "server/fusion.h"

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace ostnav::server {

class TrackingServerError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct TrackingServerOptions {
  DeviceOptions devices;  // knobs the config does not hold (NDI timeouts, ostnav-sim's path)
  TransformRepositoryOptions repository;
  // Makes the Device of a config entry in the factory's place when it returns one (nullptr: the
  // factory, server/devices/device_factory.h). Tests stand a device whose output they know in
  // for a config entry.
  std::function<std::unique_ptr<Device>(const DeviceConfig&)> make_device;
};

struct TrackingServerCounters {
  std::uint64_t frames_published = 0;
  std::uint64_t watchdog_frames = 0;  // of those, published by the watchdog
  std::uint64_t samples = 0;          // samples the repository took
  std::uint64_t refused_samples = 0;  // samples it refused (each logged, transform MISSING)
};

class TrackingServer {
 public:
  // Throws TrackingServerError (see above).
  explicit TrackingServer(const DeviceSetConfig& config, TrackingServerOptions options = {});
  ~TrackingServer();  // Stop()
  TrackingServer(const TrackingServer&) = delete;
  TrackingServer& operator=(const TrackingServer&) = delete;

  // Starts every device and the watchdog. If a device cannot start (its simulator will not
  // run, say), the ones already started are stopped and TrackingServerError names it.
  void Start();
  // Stops the devices (their last frames publish every transform MISSING) and the watchdog.
  // Safe to call twice.
  void Stop();

  FrameBus& bus() { return bus_; }
  TransformRepository& repository() { return repository_; }
  const TransformRepository& repository() const { return repository_; }
  const DeviceSetConfig& config() const { return config_; }
  const std::vector<std::unique_ptr<Device>>& devices() const { return devices_; }

  // What every frame holds, in order: the publish list, then B2 when configured.
  const std::vector<std::string>& published_names() const { return published_names_; }
  // The shortest validity window of the live transforms: the watchdog's period.
  double watchdog_window_s() const { return watchdog_window_s_; }

  TrackingServerCounters counters() const;
  // One line for the server and one per device, for logs.
  std::string Health() const;
  // The same as JSON (for GET_STATUS): counters, devices, and the last frame's statuses.
  std::string HealthJson() const;

 private:
  void OnDeviceFrame(const DeviceFrame& frame);
  // Stores a MISSING sample for `name` at or after `time_s`, so a refused sample never leaves
  // the previous pose OK. Caller holds mutex_.
  void MarkMissing(const std::string& name, double time_s);
  // Computes every published transform now and publishes the frame. Caller holds mutex_.
  void PublishLocked(const std::string& trigger);
  PublishedTransform ComputeB2(double now) const;
  void RunWatchdog();
  void CheckPaths() const;

  DeviceSetConfig config_;
  TrackingServerOptions options_;
  TransformRepository repository_;
  Fusion fusion_;
  FrameBus bus_;
  std::vector<std::unique_ptr<Device>> devices_;
  std::vector<std::string> published_names_;
  double watchdog_window_s_ = 1.0;

  // Serializes device frames and watchdog ticks: the repository's one writer per transform, and
  // frames published in sequence order.
  mutable std::mutex mutex_;
  std::uint64_t sequence_ = 0;
  double last_publish_s_ = 0;
  std::map<std::string, double> last_sample_s_;  // latest time stored per live transform
  TrackingServerCounters counters_;

  std::mutex watchdog_mutex_;
  std::condition_variable watchdog_wake_;
  bool stopping_ = false;  // guarded by watchdog_mutex_
  std::thread watchdog_;
  bool started_ = false;
};

}  // namespace ostnav::server
