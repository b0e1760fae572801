#pragma once
// A device that plays a PLUS sequence file (.igs.mha, core/sequence_file.h) back, so that the
// server, the recorder and every calibration can run on recordings exactly as on a tracker.
//
//   auto device = MakeReplayDevice(config);   // reads the whole file now; throws on a bad file
//   device->Start(callback);                  // one DeviceFrame per recorded frame
//
// Live transforms: every transform field of the file ("StylusToTrackerTransform" feeds
// StylusToTracker), each sample with its recorded status. A non-OK sample keeps its recorded
// matrix when that matrix is rigid, else identity (recordings may hold garbage there). A
// transform missing from one frame is delivered MISSING in that frame.
//
// Time: in real time (ReplayDeviceConfig::realtime), frame i is delivered when the process clock
// reaches start + (t_i - t_0), and that is its timestamp: the recorded pace, shifted to now. As
// fast as possible, each frame is stamped with the process clock when it is delivered (strictly
// increasing), so the repository judges staleness as for a live device. When looping, the next
// pass follows the last frame by one frame period.
//
// Validity window of every live transform: 2 recorded frame periods (the median spacing of the
// timestamps) plus 50 ms, as for a tracker. At the end of the file (without loop) and on Stop the
// device delivers one last frame with every transform MISSING, then Running() is false.

#include "core/device_set_config.h"
#include "core/sequence_file.h"
#include "server/devices/device.h"

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace ostnav::server {

// A replay that cannot start; the message names the device and the file.
class ReplayError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class ReplayDevice : public Device {
 public:
  // Reads the file. Throws ReplayError naming the device and the file if it cannot be read, has
  // no frames or no transforms, or its timestamps decrease.
  ReplayDevice(std::string name, ReplayDeviceConfig config);
  ~ReplayDevice() override;  // Stop()
  ReplayDevice(const ReplayDevice&) = delete;
  ReplayDevice& operator=(const ReplayDevice&) = delete;

  const std::string& name() const override { return name_; }
  std::vector<LiveTransformSpec> LiveTransforms() const override;
  double FrameRateHz() const override { return 1.0 / frame_period_s_; }
  void Start(DeviceFrameCallback callback) override;
  void Stop() override;
  std::string Health() const override;
  bool Running() const override { return running_.load(); }

  // The recorded frame period (median timestamp spacing), s.
  double frame_period_s() const { return frame_period_s_; }
  std::size_t file_frames() const { return sequence_.frames.size(); }
  // Recorded frames delivered so far (every pass of a loop counts).
  std::uint64_t frames_delivered() const { return frames_delivered_.load(); }
  // True once the file has been played to its end (never while looping).
  bool finished() const { return finished_.load(); }

 private:
  void Run(DeviceFrameCallback callback);
  // The frame's samples, stamped `time_s`.
  DeviceFrame MakeFrame(const SequenceFrame& recorded, double time_s) const;
  DeviceFrame MissingFrame(double time_s) const;
  // Waits until the process clock reaches `time_s`; false if Stop came first.
  bool WaitUntil(double time_s);

  std::string name_;
  ReplayDeviceConfig config_;
  Sequence sequence_;
  std::vector<std::string> transform_names_;  // in order of first appearance in the file
  double frame_period_s_ = 0.05;

  std::thread thread_;
  std::mutex wait_mutex_;
  std::condition_variable wake_;
  bool stop_requested_ = false;  // guarded by wait_mutex_
  std::atomic<bool> running_{false};
  std::atomic<bool> finished_{false};
  std::atomic<std::uint64_t> frames_delivered_{0};
  std::atomic<std::uint64_t> passes_{0};
};

// The factory's entry point for a `"type": "replay"` device. Throws ReplayError (see above) or
// std::invalid_argument if the config is not a replay device.
std::unique_ptr<Device> MakeReplayDevice(const DeviceConfig& config);

}  // namespace ostnav::server
