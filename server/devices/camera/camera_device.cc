#include "server/devices/camera/camera_device.h"

#include "core/clock.h"
#include "core/logging.h"

#include <sstream>
#include <stdexcept>

namespace ostnav::server {

CameraDevice::CameraDevice(CameraDeviceOptions options, std::unique_ptr<CameraFrameSource> source)
    : options_(std::move(options)), source_(std::move(source)), detector_(options_.detector) {
  if (options_.bodies.empty()) throw std::invalid_argument("camera device: no bodies to track");
  if (!source_) throw std::invalid_argument("camera device: no frame source");
  for (const TagLayout& body : options_.bodies)
    if (body.family != options_.detector.family)
      throw std::invalid_argument("camera device: body " + body.body + " uses " + body.family +
                                  " but the detector looks for " + options_.detector.family);
  last_ok_.resize(options_.bodies.size());
}

CameraDevice::~CameraDevice() {
  Stop();
}

std::string CameraDevice::TransformName(const TagLayout& body) const {
  std::string name = body.body;
  name += "To";
  name += options_.camera_frame;
  return name;
}

std::vector<LiveTransformSpec> CameraDevice::LiveTransforms() const {
  std::vector<LiveTransformSpec> specs;
  for (const TagLayout& body : options_.bodies)
    specs.push_back({TransformName(body), 2.0 / options_.frame_rate_hz + 0.01});
  return specs;
}

DeviceFrame CameraDevice::Process(const CameraImage& image) {
  DeviceFrame frame;
  frame.device = options_.name;
  const std::vector<TagDetection> tags =
      detector_.Detect({image.pixels.data(), image.width, image.height, image.width});
  frame.host_receive_s = NowSeconds();
  ++frames_;
  tags_seen_ += tags.size();
  for (std::size_t b = 0; b < options_.bodies.size(); ++b) {
    const TagLayout& body = options_.bodies[b];
    std::optional<Rigid3> previous;
    if (last_ok_[b] &&
        image.timestamp_s - last_ok_[b]->timestamp_s <= options_.previous_pose_max_age_s)
      previous = last_ok_[b]->transform;
    LiveSample sample;
    sample.transform_name = TransformName(body);
    sample.pose.timestamp_s = image.timestamp_s;
    sample.pose.status = PoseStatus::kMissing;
    const std::optional<BodyPose> pose =
        EstimateBodyPose(body, tags, options_.intrinsics, options_.pose, previous);
    if (pose) {
      sample.pose.transform = pose->body_to_camera;
      sample.pose.covariance = pose->covariance;
      sample.pose.status = pose->ambiguous ? PoseStatus::kInvalid : PoseStatus::kOk;
      if (sample.pose.ok()) last_ok_[b] = sample.pose;
    }
    frame.samples.push_back(sample);
  }
  return frame;
}

void CameraDevice::Start(DeviceFrameCallback callback) {
  if (thread_.joinable()) return;
  callback_ = std::move(callback);
  stop_ = false;
  running_ = true;
  thread_ = std::thread([this] { Run(); });
}

void CameraDevice::Run() {
  while (!stop_) {
    std::optional<CameraImage> image = source_->Next();
    if (!image) {
      if (source_->Finished()) break;
      continue;
    }
    const DeviceFrame frame = Process(*image);
    for (const LiveSample& s : frame.samples) delivered_ok_ = delivered_ok_ || s.pose.ok();
    callback_(frame);
  }
  running_ = false;
}

void CameraDevice::Stop() {
  if (!thread_.joinable()) return;
  stop_ = true;
  thread_.join();
  running_ = false;
  if (delivered_ok_ && callback_) {
    // The last word on every body: not tracked any more.
    DeviceFrame last;
    last.device = options_.name;
    last.host_receive_s = NowSeconds();
    for (const TagLayout& body : options_.bodies) {
      LiveSample sample;
      sample.transform_name = TransformName(body);
      sample.pose.status = PoseStatus::kMissing;
      sample.pose.timestamp_s = last.host_receive_s;
      last.samples.push_back(sample);
    }
    callback_(last);
    delivered_ok_ = false;
  }
}

std::string CameraDevice::Health() const {
  std::ostringstream text;
  const std::uint64_t frames = frames_;
  text << (running_ ? "tracking" : "stopped") << ", " << frames << " frames";
  if (frames > 0) text << ", " << static_cast<double>(tags_seen_) / frames << " tags per frame";
  return text.str();
}

}  // namespace ostnav::server
