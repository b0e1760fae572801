#include "server/devices/ndi/ndi_device.h"

#include "core/logging.h"

#include <sstream>
#include <stdexcept>

namespace ostnav::server {
namespace {

// The commonly quoted 3D RMS accuracies per marker (as the simulator's tracker models).
double MarkerNoiseRmsMm(const NdiDeviceConfig& ndi) {
  if (ndi.marker_noise_rms_mm) return *ndi.marker_noise_rms_mm;
  return ndi.model == NdiModel::kVega ? 0.12 : 0.25;
}

}  // namespace

NdiDevice::NdiDevice(const DeviceConfig& config, const DeviceSetConfig& set,
                     NdiDeviceOptions options)
    : name_(config.name), options_(std::move(options)) {
  if (config.type != DeviceType::kNdi || !config.ndi) {
    throw std::invalid_argument("device \"" + config.name + "\" is not an NDI tracker");
  }
  ndi_ = *config.ndi;
  tools_ = NdiTracker::ToolsFromConfig(set, name_);
  if (tools_.empty()) {
    throw std::invalid_argument("NDI device \"" + name_ +
                                "\" has no tools: list tools with \"device\": \"" + name_ +
                                "\" in the config");
  }
  const double default_window_s = 2.0 / FrameRateHz() + options_.validity_margin_s;
  for (const NdiToolDefinition& tool : tools_) {
    const ToolConfig* tool_config = set.FindTool(tool.name);
    LiveTransformSpec spec;
    spec.name = tool.name + "ToTracker";
    spec.validity_window_s = tool_config != nullptr && tool_config->validity_s
                                 ? *tool_config->validity_s
                                 : default_window_s;
    live_.push_back(spec);
    try {
      fit_covariance_.emplace(tool.name, ndi::MarkerFitCovariance(tool.rom.geometry.markers_mm,
                                                                  MarkerNoiseRmsMm(ndi_)));
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("NDI device \"" + name_ + "\", tool \"" + tool.name +
                                  "\": " + e.what());
    }
  }
}

NdiDevice::~NdiDevice() {
  Stop();
}

void NdiDevice::Start(DeviceFrameCallback callback) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (tracker_) return;
  callback_ = std::move(callback);
  NdiDeviceConfig driver_config = ndi_;
  if (ndi_.simulate) {
    // The simulator stands where the tracker would: on the configured TCP address, or on a
    // pseudo-terminal of its own that the driver then opens as its serial port.
    std::vector<std::string> arguments;
    if (ndi_.transport == NdiTransport::kTcp) {
      arguments = {"--tcp", ndi_.tcp->host + ":" + std::to_string(ndi_.tcp->port)};
    } else {
      arguments = {"--pty"};
    }
    if (!ndi_.simulate->scenario.empty()) {
      arguments.push_back("--scenario");
      arguments.push_back(ndi_.simulate->scenario.string());
    }
    simulator_ = std::make_unique<SimProcess>(arguments, options_.simulator);
    if (ndi_.transport == NdiTransport::kSerial) {
      driver_config.serial->port = simulator_->address();
      driver_config.serial->hardware_handshake = false;  // a pty has no RTS/CTS lines
    }
  }
  tracker_ = std::make_unique<NdiTracker>(
      driver_config, tools_,
      [this](const std::vector<NdiToolMeasurement>& measurements) { Deliver(measurements); },
      options_.timing);
  tracker_->Start();
  OSTNAV_LOG_INFO("device " << name_ << ": NDI " << ToString(ndi_.model) << " over "
                            << ToString(ndi_.transport) << ", " << tools_.size() << " tools"
                            << (simulator_ ? ", simulated at " + simulator_->address() : ""));
}

void NdiDevice::Deliver(const std::vector<NdiToolMeasurement>& measurements) {
  DeviceFrame frame;
  frame.device = name_;
  frame.samples.reserve(measurements.size());
  for (const NdiToolMeasurement& m : measurements) {
    frame.samples.push_back({m.tool_name + "ToTracker", m.tool_to_tracker});
    const auto fit = fit_covariance_.find(m.tool_name);
    if (m.tool_to_tracker.ok() && fit != fit_covariance_.end()) {
      frame.samples.back().pose.covariance = fit->second.InTracker(m.tool_to_tracker.transform);
    }
    frame.host_receive_s = std::max(frame.host_receive_s, m.host_receive_s);
  }
  callback_(frame);
}

void NdiDevice::Stop() {
  NdiTracker* tracker = nullptr;
  SimProcess* simulator = nullptr;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    tracker = tracker_.get();
    simulator = simulator_.get();
  }
  // The driver first (its last frame says MISSING), then the simulator it talked to. Both stay
  // (stopped) so that their counters can still be read; both Stops are safe to repeat.
  if (tracker) tracker->Stop();
  if (simulator) simulator->Stop();
}

bool NdiDevice::Running() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return tracker_ && tracker_->tracking();
}

const NdiTrackerCounters* NdiDevice::counters() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return tracker_ ? &tracker_->counters() : nullptr;
}

std::string NdiDevice::simulator_address() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return simulator_ ? simulator_->address() : std::string();
}

std::string NdiDevice::Health() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::ostringstream out;
  out << "NDI " << ToString(ndi_.model);
  if (!tracker_) {
    out << ", not started";
    return out.str();
  }
  const NdiTrackerCounters& c = tracker_->counters();
  out << (tracker_->tracking() ? ", tracking" : ", not tracking") << ", " << c.frames << " frames, "
      << c.dropped_frames << " dropped, " << c.link.bad_crc << " bad CRC, " << c.link.truncated
      << " truncated, " << c.link.timeouts << " timeouts, " << c.losses << " losses, "
      << c.reconnects << " reconnects";
  if (simulator_) out << ", simulated at " << simulator_->address();
  return out.str();
}

}  // namespace ostnav::server
