#pragma once
// The NDI tracker as a server Device: wraps the driver (ndi_tracker.h) so that each polled frame
// becomes one DeviceFrame of ToolToTracker samples ("StylusToTracker"), and, when the config says
// "simulate", starts the virtual operating room (ostnav-sim, server/sim_process.h) first and
// points the driver at it.
//
//   NdiDevice device(config, set);     // loads the tools' .rom files / JSON geometries now
//   device.Start(callback);            // simulator (if any), then the driver's thread
//   device.Stop();                     // the driver delivers every tool MISSING, sim stopped
//
// Validity window of each tool: its validity_s from the config, or two frame periods of the
// model's rate plus a margin (Vicra 20 Hz: 2 x 50 ms + 50 ms = 150 ms), so that one dropped
// frame is tolerated and two in a row make the tool MISSING.
//
// Every OK pose carries the covariance of its marker fit (ndi/marker_fit_covariance.h) from the
// tool's geometry and the tracker's marker noise (the config's marker_noise_rms_mm, or the
// model's quoted accuracy).

#include "core/device_set_config.h"
#include "ndi/marker_fit_covariance.h"
#include "server/devices/device.h"
#include "server/devices/ndi/ndi_tracker.h"
#include "server/sim_process.h"

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace ostnav::server {

struct NdiDeviceOptions {
  NdiTrackerTiming timing;          // the driver's timeouts (tests shorten them)
  SimProcessOptions simulator;      // where ostnav-sim is, when the config simulates
  double validity_margin_s = 0.05;  // added to two frame periods for the default window
};

class NdiDevice : public Device {
 public:
  // Throws std::invalid_argument if `config` is not an NDI device or has no tools in `set`, and
  // what NdiTracker::LoadTools throws for a tool definition that cannot be read.
  NdiDevice(const DeviceConfig& config, const DeviceSetConfig& set, NdiDeviceOptions options = {});
  ~NdiDevice() override;  // Stop()
  NdiDevice(const NdiDevice&) = delete;
  NdiDevice& operator=(const NdiDevice&) = delete;

  const std::string& name() const override { return name_; }
  std::vector<LiveTransformSpec> LiveTransforms() const override { return live_; }
  double FrameRateHz() const override { return NdiTracker::FrameRateHz(ndi_.model); }
  // Throws SimProcessError when the simulator it should start cannot be started.
  void Start(DeviceFrameCallback callback) override;
  void Stop() override;
  std::string Health() const override;
  bool Running() const override;

  // The driver's counters; nullptr before Start. Valid as long as the device.
  const NdiTrackerCounters* counters() const;
  // Where the simulator serves ("127.0.0.1:8765", "/dev/pts/5"); empty without one.
  std::string simulator_address() const;

 private:
  void Deliver(const std::vector<NdiToolMeasurement>& measurements);

  std::string name_;
  NdiDeviceConfig ndi_;
  std::vector<NdiToolDefinition> tools_;
  std::vector<LiveTransformSpec> live_;
  // Per tool (by name): the covariance of its marker fit, given to every OK pose, so NDI poses
  // can be fused with the cameras' by covariance (server/fusion.h).
  std::map<std::string, ndi::MarkerFitCovariance> fit_covariance_;
  NdiDeviceOptions options_;
  DeviceFrameCallback callback_;
  mutable std::mutex mutex_;  // guards the two below against Health() from other threads
  std::unique_ptr<SimProcess> simulator_;  // created by Start, kept after Stop
  std::unique_ptr<NdiTracker> tracker_;    // created by Start, kept after Stop
};

}  // namespace ostnav::server
