#include "server/devices/replay/replay_device.h"

#include "core/clock.h"
#include "core/logging.h"
#include "core/rigid_transform.h"

#include <algorithm>
#include <chrono>
#include <sstream>
#include <utility>

namespace ostnav::server {
namespace {

// Margin added to two frame periods for the validity window (host scheduling, as for a tracker).
constexpr double kValidityMarginS = 0.05;
// Frame period assumed for a file with a single frame or no spacing at all.
constexpr double kDefaultFramePeriodS = 0.05;

// Median of the positive timestamp spacings; the default when there are none.
double MedianFramePeriod(const std::vector<SequenceFrame>& frames) {
  std::vector<double> spacings;
  for (std::size_t i = 1; i < frames.size(); ++i) {
    const double dt = frames[i].timestamp_s - frames[i - 1].timestamp_s;
    if (dt > 0) spacings.push_back(dt);
  }
  if (spacings.empty()) return kDefaultFramePeriodS;
  std::nth_element(spacings.begin(), spacings.begin() + spacings.size() / 2, spacings.end());
  return spacings[spacings.size() / 2];
}

std::string Describe(const std::string& name, const ReplayDeviceConfig& config) {
  std::string text = "replay device '";
  text += name;
  text += "' (";
  text += config.file.string();
  text += ")";
  return text;
}

}  // namespace

ReplayDevice::ReplayDevice(std::string name, ReplayDeviceConfig config)
    : name_(std::move(name)), config_(std::move(config)) {
  try {
    sequence_ = ReadSequenceFile(config_.file);
  } catch (const std::exception& error) {
    std::string message = Describe(name_, config_);
    message += ": cannot read the recording: ";
    message += error.what();
    throw ReplayError(message);
  }
  const auto& frames = sequence_.frames;
  if (frames.empty()) throw ReplayError(Describe(name_, config_) + ": the recording has no frames");
  for (std::size_t i = 0; i < frames.size(); ++i) {
    if (i > 0 && frames[i].timestamp_s < frames[i - 1].timestamp_s) {
      std::ostringstream message;
      message << Describe(name_, config_) << ": frame " << i << " has timestamp "
              << frames[i].timestamp_s << " s, before frame " << i - 1 << "'s "
              << frames[i - 1].timestamp_s << " s";
      throw ReplayError(message.str());
    }
    for (const SequenceTransform& transform : frames[i].transforms) {
      if (std::find(transform_names_.begin(), transform_names_.end(), transform.name) ==
          transform_names_.end()) {
        transform_names_.push_back(transform.name);
      }
    }
  }
  if (transform_names_.empty()) {
    throw ReplayError(Describe(name_, config_) + ": the recording has no transform fields");
  }
  frame_period_s_ = MedianFramePeriod(frames);
  OSTNAV_LOG_INFO(Describe(name_, config_)
                  << ": " << frames.size() << " frames, " << transform_names_.size()
                  << " transforms, frame period " << frame_period_s_ * 1e3 << " ms, "
                  << (config_.realtime ? "real time" : "as fast as possible")
                  << (config_.loop ? ", looping" : ""));
}

ReplayDevice::~ReplayDevice() {
  Stop();
}

std::vector<LiveTransformSpec> ReplayDevice::LiveTransforms() const {
  std::vector<LiveTransformSpec> specs;
  for (const std::string& name : transform_names_) {
    specs.push_back({name, 2 * frame_period_s_ + kValidityMarginS});
  }
  return specs;
}

void ReplayDevice::Start(DeviceFrameCallback callback) {
  if (thread_.joinable()) return;
  {
    std::lock_guard lock(wait_mutex_);
    stop_requested_ = false;
  }
  finished_ = false;
  running_ = true;
  thread_ = std::thread([this, callback = std::move(callback)] { Run(callback); });
}

void ReplayDevice::Stop() {
  {
    std::lock_guard lock(wait_mutex_);
    stop_requested_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
  running_ = false;
}

std::string ReplayDevice::Health() const {
  std::ostringstream text;
  text << "replay of " << config_.file.filename().string() << ": ";
  if (finished_) {
    text << "finished";
  } else if (running_) {
    text << "playing";
  } else {
    text << "stopped";
  }
  text << ", " << frames_delivered_.load() << " frames delivered of " << sequence_.frames.size();
  if (config_.loop) text << ", pass " << passes_.load() + 1;
  return text.str();
}

bool ReplayDevice::WaitUntil(double time_s) {
  std::unique_lock lock(wait_mutex_);
  while (!stop_requested_) {
    const double remaining_s = time_s - NowSeconds();
    if (remaining_s <= 0) return true;
    wake_.wait_for(lock, std::chrono::duration<double>(remaining_s));
  }
  return false;
}

DeviceFrame ReplayDevice::MakeFrame(const SequenceFrame& recorded, double time_s) const {
  DeviceFrame frame;
  frame.device = name_;
  frame.host_receive_s = time_s;
  for (const std::string& name : transform_names_) {
    LiveSample sample;
    sample.transform_name = name;
    sample.pose.timestamp_s = time_s;
    sample.pose.status = PoseStatus::kMissing;
    if (const SequenceTransform* transform = recorded.FindTransform(name)) {
      sample.pose.status = transform->status;
      try {
        sample.pose.transform = FromMatrix(transform->matrix);
      } catch (const GeometryError&) {
        // An OK pose must be rigid: a file that says otherwise is not trusted for that sample.
        if (sample.pose.status == PoseStatus::kOk) sample.pose.status = PoseStatus::kInvalid;
        sample.pose.transform = Rigid3::Identity();
      }
    }
    frame.samples.push_back(std::move(sample));
  }
  return frame;
}

DeviceFrame ReplayDevice::MissingFrame(double time_s) const {
  DeviceFrame frame;
  frame.device = name_;
  frame.host_receive_s = time_s;
  for (const std::string& name : transform_names_) {
    LiveSample sample;
    sample.transform_name = name;
    sample.pose.timestamp_s = time_s;
    sample.pose.status = PoseStatus::kMissing;
    frame.samples.push_back(std::move(sample));
  }
  return frame;
}

void ReplayDevice::Run(DeviceFrameCallback callback) {
  const auto& frames = sequence_.frames;
  const double recorded_start_s = frames.front().timestamp_s;
  const double recorded_length_s = frames.back().timestamp_s - recorded_start_s + frame_period_s_;
  const double start_s = NowSeconds();
  double last_time_s = -1e300;
  bool stopped = false;
  for (std::uint64_t pass = 0; !stopped; ++pass) {
    passes_ = pass;
    for (const SequenceFrame& recorded : frames) {
      double time_s = 0;
      if (config_.realtime) {
        time_s = start_s + static_cast<double>(pass) * recorded_length_s +
                 (recorded.timestamp_s - recorded_start_s);
        if (!WaitUntil(time_s)) {
          stopped = true;
          break;
        }
      } else {
        std::lock_guard lock(wait_mutex_);
        if (stop_requested_) {
          stopped = true;
          break;
        }
        time_s = NowSeconds();
      }
      // Repository samples must have increasing times (duplicate recorded stamps, clock ticks).
      time_s = std::max(time_s, last_time_s + 1e-6);
      last_time_s = time_s;
      callback(MakeFrame(recorded, time_s));
      ++frames_delivered_;
    }
    if (!config_.loop) break;
  }
  if (!stopped) {
    finished_ = true;
    OSTNAV_LOG_INFO(Describe(name_, config_)
                    << ": finished after " << frames_delivered_.load() << " frames");
  }
  // Whoever consumes the poses sees the device go away, never a last OK pose that lingers.
  if (frames_delivered_ > 0) callback(MissingFrame(std::max(NowSeconds(), last_time_s + 1e-6)));
  running_ = false;
}

std::unique_ptr<Device> MakeReplayDevice(const DeviceConfig& config) {
  if (config.type != DeviceType::kReplay || !config.replay) {
    std::string message = "device '";
    message += config.name;
    message += "' is not a replay device";
    throw std::invalid_argument(message);
  }
  return std::make_unique<ReplayDevice>(config.name, *config.replay);
}

}  // namespace ostnav::server
