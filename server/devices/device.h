#pragma once
// A tracking device as the server sees it: something that, on its own thread, delivers frames of
// live transform samples ("StylusToTracker" with its pose, status and time). The NDI tracker, the
// replay of a sequence file and (later) the AprilTag cameras are Devices; the tracking server
// declares their live transforms in the repository and feeds every frame into it.
//
//   std::unique_ptr<Device> device = MakeDevice(config, set);   // server/devices/device_factory.h
//   for (const auto& live : device->LiveTransforms()) repository.DeclareLive(live.name, ...);
//   device->Start([&](const DeviceFrame& frame) { ... });        // returns at once
//   device->Stop();                                              // the last frame says MISSING

#include "core/timed_pose.h"

#include <functional>
#include <string>
#include <vector>

namespace ostnav::server {

// One new sample of one live transform.
struct LiveSample {
  std::string transform_name;  // FromToTo: "StylusToTracker"
  TimedPose pose;              // from_to_to, status, measurement time (process clock), covariance
};

// Everything a device measured at one instant (one NDI frame, one replayed frame).
struct DeviceFrame {
  std::string device;               // the device's name in the device-set config
  std::vector<LiveSample> samples;  // one per live transform the device feeds
  double host_receive_s = 0;        // when the data was complete on the host (process clock)
};

using DeviceFrameCallback = std::function<void(const DeviceFrame&)>;

// A live transform a device feeds, with how long one sample stays valid.
struct LiveTransformSpec {
  std::string name;              // "StylusToTracker"
  double validity_window_s = 0;  // the tool's validity_s, or 2 frame periods plus margin
};

class Device {
 public:
  virtual ~Device() = default;
  virtual const std::string& name() const = 0;
  // The live transforms this device feeds; known before Start, constant afterwards.
  virtual std::vector<LiveTransformSpec> LiveTransforms() const = 0;
  // Nominal frames per second (for the default validity windows and the watchdog).
  virtual double FrameRateHz() const = 0;
  // Starts the device thread and returns at once. The callback runs on that thread, must not
  // throw and must be quick (it feeds the repository and the publishers).
  virtual void Start(DeviceFrameCallback callback) = 0;
  // Stops the thread; a device that was delivering OK poses delivers one last frame with every
  // transform MISSING first. Safe to call twice.
  virtual void Stop() = 0;
  // One line of health for logs and GET_STATUS ("tracking, 1234 frames, 0 dropped, 2 bad CRC").
  virtual std::string Health() const = 0;
  // True while the device delivers (connected and tracking, or replaying).
  virtual bool Running() const = 0;
};

}  // namespace ostnav::server
