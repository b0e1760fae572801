#include "server/tracking_server.h"

#include "calibration/hmd_compensation.h"
#include "core/clock.h"
#include "core/logging.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

namespace ostnav::server {
namespace {

constexpr const char* kTrackerFrame = "Tracker";

std::string JoinFrames(const std::vector<std::string>& frames) {
  std::string text;
  for (const std::string& frame : frames) {
    if (!text.empty()) text += ", ";
    text += frame;
  }
  return text.empty() ? "none" : text;
}

// The first few refusals are logged, then one in a hundred: a device that keeps sending bad
// samples must not flood the log.
bool ShouldLogRefusal(std::uint64_t count) {
  return count <= 5 || count % 100 == 0;
}

}  // namespace

TrackingServer::TrackingServer(const DeviceSetConfig& config, TrackingServerOptions options)
    : config_(config),
      options_(std::move(options)),
      repository_(options_.repository),
      fusion_(config_.fusion) {
  const std::string file = config_.file.string();
  for (const DeviceConfig& device_config : config_.devices) {
    try {
      std::unique_ptr<Device> device;
      if (options_.make_device) device = options_.make_device(device_config);
      devices_.push_back(device ? std::move(device)
                                : MakeDevice(device_config, config_, options_.devices));
    } catch (const std::exception& e) {
      throw TrackingServerError(file + ": device \"" + device_config.name + "\": " + e.what());
    }
  }
  for (const std::filesystem::path& calibration : config_.calibrations) {
    try {
      repository_.LoadStatic(calibration);
    } catch (const TransformRepositoryError& e) {
      throw TrackingServerError(file + ": calibrations: " + e.what());
    }
  }
  for (const std::unique_ptr<Device>& device : devices_) {
    const std::vector<LiveTransformSpec> live = device->LiveTransforms();
    try {
      fusion_.AddSource(device->name(), live);
    } catch (const FusionError& e) {
      throw TrackingServerError(file + ": devices: " + e.what());
    }
  }
  watchdog_window_s_ = 0;
  for (const LiveTransformSpec& spec : fusion_.Outputs()) {
    try {
      repository_.DeclareLive(spec.name, spec.validity_window_s);
    } catch (const TransformRepositoryError& e) {
      throw TrackingServerError(file + ": device \"" + fusion_.SourceOf(spec.name) + "\" feeds " +
                                spec.name + ", which cannot be live: " + e.what());
    }
    last_sample_s_[spec.name] = -1e300;
    watchdog_window_s_ = watchdog_window_s_ == 0
                             ? spec.validity_window_s
                             : std::min(watchdog_window_s_, spec.validity_window_s);
  }
  try {
    fusion_.Check(repository_);
  } catch (const FusionError& e) {
    throw TrackingServerError(file + ": " + e.what());
  }
  if (watchdog_window_s_ <= 0) watchdog_window_s_ = 1.0;  // statics only: a slow heartbeat

  for (const TransformName& name : config_.publish) published_names_.push_back(name.ToString());
  if (config_.hmd) published_names_.push_back(config_.hmd->Published().ToString());
  CheckPaths();
  OSTNAV_LOG_INFO("transform repository:\n" << repository_.Describe());
}

TrackingServer::~TrackingServer() {
  Stop();
}

// Every published transform, and every input of B2, must connect in the frame graph; what is
// not connected now never will be (the graph's structure is fixed once the server runs).
void TrackingServer::CheckPaths() const {
  const std::string file = config_.file.string();
  auto check = [&](const std::string& field, const TransformName& name, const std::string& hint) {
    const TransformResult result = repository_.Get(name, NowSeconds());
    if (result.pose.status != PoseStatus::kInvalid) return;
    std::string message = file + ": " + field + ": " + name.ToString() + " cannot be computed: ";
    message += result.reason;
    message += " (known frames: " + JoinFrames(repository_.Frames()) + "); " + hint;
    throw TrackingServerError(message);
  };
  const std::string publish_hint =
      "a tool gives <Tool>ToTracker, and a file in \"calibrations\" must define every other frame";
  for (std::size_t i = 0; i < config_.publish.size(); ++i) {
    check("publish[" + std::to_string(i) + "]", config_.publish[i], publish_hint);
  }
  if (config_.hmd) {
    const HmdCompensationConfig& hmd = *config_.hmd;
    const std::string calibration_hint = "list the file that defines it in \"calibrations\"";
    check("hmd.hmd_tool", TransformName(hmd.hmd_tool, kTrackerFrame),
          "the HMD tool must be tracked by a device");
    check("hmd.patient_tool", TransformName(hmd.patient_tool, kTrackerFrame),
          "the patient tool must be tracked by a device");
    check("hmd.display_calibration", hmd.display_calibration, calibration_hint);
    check("hmd.model_registration", hmd.model_registration, calibration_hint);
  }
}

void TrackingServer::Start() {
  if (started_) return;
  started_ = true;
  {
    std::lock_guard<std::mutex> lock(watchdog_mutex_);
    stopping_ = false;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    last_publish_s_ = NowSeconds();
  }
  for (const std::unique_ptr<Device>& device : devices_) {
    try {
      device->Start([this](const DeviceFrame& frame) { OnDeviceFrame(frame); });
    } catch (const std::exception& e) {
      Stop();
      throw TrackingServerError("device \"" + device->name() + "\" cannot start: " + e.what());
    }
  }
  watchdog_ = std::thread([this] { RunWatchdog(); });
  OSTNAV_LOG_INFO("tracking server started: "
                  << devices_.size() << " devices, publishing " << published_names_.size()
                  << " transforms, watchdog window " << watchdog_window_s_ << " s");
}

void TrackingServer::Stop() {
  for (const std::unique_ptr<Device>& device : devices_) device->Stop();
  {
    std::lock_guard<std::mutex> lock(watchdog_mutex_);
    stopping_ = true;
  }
  watchdog_wake_.notify_all();
  if (watchdog_.joinable()) watchdog_.join();
  started_ = false;
}

void TrackingServer::OnDeviceFrame(const DeviceFrame& frame) {
  std::lock_guard<std::mutex> lock(mutex_);
  for (const LiveSample& sample : frame.samples) {
    try {
      std::optional<LiveSample> output = fusion_.Fuse(frame.device, sample, repository_);
      if (!output) continue;
      TimedPose& pose = output->pose;
      // A device's "lost" report is stamped with the receive clock, which may lag the filtered
      // frame times a little: it carries no pose, so it goes in just after the latest sample.
      const auto last = last_sample_s_.find(output->transform_name);
      if (!pose.ok() && last != last_sample_s_.end() && pose.timestamp_s <= last->second) {
        pose.timestamp_s = last->second + 1e-6;
      }
      repository_.UpdateLive(output->transform_name, pose);
      ++counters_.samples;
      last_sample_s_[output->transform_name] = pose.timestamp_s;
    } catch (const std::exception& e) {
      ++counters_.refused_samples;
      if (ShouldLogRefusal(counters_.refused_samples)) {
        OSTNAV_LOG_WARNING("device " << frame.device << ": sample of " << sample.transform_name
                                     << " refused (" << counters_.refused_samples
                                     << " so far): " << e.what()
                                     << "; the transform is MISSING until the next good sample");
      }
      const std::string output = fusion_.OutputOf(frame.device, sample.transform_name);
      if (last_sample_s_.contains(output)) MarkMissing(output, sample.pose.timestamp_s);
    }
  }
  PublishLocked(frame.device);
}

void TrackingServer::MarkMissing(const std::string& name, double time_s) {
  double& last_s = last_sample_s_[name];
  TimedPose missing;
  missing.status = PoseStatus::kMissing;
  const double after_last_s = last_s + 1e-6;
  missing.timestamp_s = std::isfinite(time_s) ? std::max(time_s, after_last_s) : after_last_s;
  if (missing.timestamp_s < -1e299) missing.timestamp_s = NowSeconds();  // never updated
  try {
    repository_.UpdateLive(name, missing);
    last_s = missing.timestamp_s;
  } catch (const std::exception& e) {
    OSTNAV_LOG_ERROR("cannot mark " << name << " MISSING: " << e.what());
  }
}

PublishedTransform TrackingServer::ComputeB2(double now) const {
  const HmdCompensationConfig& hmd = *config_.hmd;
  PublishedTransform b2;
  b2.name = hmd.Published().ToString();
  const TransformResult hmd_to_tracker = repository_.Get(hmd.hmd_tool, kTrackerFrame, now);
  const TransformResult patient_to_tracker = repository_.Get(hmd.patient_tool, kTrackerFrame, now);
  const TransformResult vcs_to_hmd = repository_.Get(hmd.display_calibration, now);
  const TransformResult model_to_patient = repository_.Get(hmd.model_registration, now);
  std::string reason;
  for (const TransformResult* input :
       {&hmd_to_tracker, &patient_to_tracker, &vcs_to_hmd, &model_to_patient}) {
    if (input->ok()) continue;
    if (!reason.empty()) reason += "; ";
    reason += input->reason;
  }
  if (!vcs_to_hmd.ok() || !model_to_patient.ok()) {
    b2.pose.status = PoseStatus::kInvalid;
    b2.pose.timestamp_s = now;
    b2.reason = reason;
    return b2;
  }
  try {
    b2.pose = calibration::ModelToVcs(model_to_patient.pose.transform, vcs_to_hmd.pose.transform,
                                      hmd_to_tracker.pose, patient_to_tracker.pose);
  } catch (const std::exception& e) {
    b2.pose = TimedPose{};
    b2.pose.status = PoseStatus::kInvalid;
    b2.pose.timestamp_s = now;
    reason = e.what();
  }
  if (!b2.pose.ok()) b2.reason = reason;
  return b2;
}

void TrackingServer::PublishLocked(const std::string& trigger) {
  PublishedFrame frame;
  const double now = NowSeconds();
  frame.sequence = ++sequence_;
  frame.time_s = now;
  frame.trigger = trigger;
  frame.transforms.reserve(published_names_.size());
  for (const TransformName& name : config_.publish) {
    const TransformResult result = repository_.Get(name, now);
    PublishedTransform published;
    published.name = name.ToString();
    published.pose = result.pose;
    if (!result.ok()) published.reason = result.reason;
    frame.transforms.push_back(std::move(published));
  }
  if (config_.hmd) frame.transforms.push_back(ComputeB2(now));
  last_publish_s_ = now;
  ++counters_.frames_published;
  if (trigger == "watchdog") ++counters_.watchdog_frames;
  bus_.Publish(frame);
}

void TrackingServer::RunWatchdog() {
  // Looks four times per window, so a silent window is noticed within 1.25 windows at worst.
  const auto period = std::chrono::duration<double>(watchdog_window_s_ / 4);
  std::unique_lock<std::mutex> wait_lock(watchdog_mutex_);
  while (!watchdog_wake_.wait_for(wait_lock, period, [this] { return stopping_; })) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (NowSeconds() - last_publish_s_ >= watchdog_window_s_) PublishLocked("watchdog");
  }
}

TrackingServerCounters TrackingServer::counters() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return counters_;
}

std::string TrackingServer::Health() const {
  const TrackingServerCounters c = counters();
  std::ostringstream out;
  out << "server: " << c.frames_published << " frames published (" << c.watchdog_frames
      << " by the watchdog), " << c.samples << " samples, " << c.refused_samples << " refused";
  for (const std::unique_ptr<Device>& device : devices_) {
    out << "\n  " << device->name() << ": " << device->Health();
  }
  return out.str();
}

std::string TrackingServer::HealthJson() const {
  const TrackingServerCounters c = counters();
  nlohmann::json json;
  json["frames_published"] = c.frames_published;
  json["watchdog_frames"] = c.watchdog_frames;
  json["samples"] = c.samples;
  json["refused_samples"] = c.refused_samples;
  json["devices"] = nlohmann::json::array();
  for (const std::unique_ptr<Device>& device : devices_) {
    json["devices"].push_back(
        {{"name", device->name()}, {"running", device->Running()}, {"health", device->Health()}});
  }
  json["transforms"] = nlohmann::json::array();
  const PublishedFrame last = bus_.Last();
  for (const PublishedTransform& transform : last.transforms) {
    json["transforms"].push_back({{"name", transform.name},
                                  {"status", std::string(ToString(transform.pose.status))},
                                  {"reason", transform.reason}});
  }
  return json.dump();
}

}  // namespace ostnav::server
