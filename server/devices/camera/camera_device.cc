#include "server/devices/camera/camera_device.h"

#include "core/clock.h"
#include "core/logging.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <sstream>
#include <stdexcept>

namespace ostnav::server {
namespace {

// A pose is stamped at exposure (or arrival) and published after detection: its validity window
// is two frame periods plus this allowance for the detection itself.
constexpr double kProcessingAllowance_s = 0.05;

}  // namespace

double CameraDevice::ValidityWindow() const {
  return options_.validity_s > 0 ? options_.validity_s
                                 : 2.0 / options_.frame_rate_hz + kProcessingAllowance_s;
}

namespace {

RoiSchedulerOptions AlignedToDecimation(RoiSchedulerOptions roi, double decimation) {
  roi.alignment_px = 4 * std::max(1, static_cast<int>(std::lround(decimation)));
  return roi;
}

}  // namespace

CameraDevice::CameraDevice(CameraDeviceOptions options, std::unique_ptr<CameraFrameSource> source)
    : options_(std::move(options)),
      source_(std::move(source)),
      detector_(options_.detector),
      roi_(AlignedToDecimation(options_.roi, options_.detector.decimation), options_.intrinsics,
           options_.bodies) {
  if (options_.bodies.empty()) throw std::invalid_argument("camera device: no bodies to track");
  if (options_.roi.search_decimation > options_.detector.decimation) {
    TagDetectorOptions coarse = options_.detector;
    coarse.decimation = options_.roi.search_decimation;
    finder_ = std::make_unique<TagDetector>(coarse);
  }
  if (!source_) throw std::invalid_argument("camera device: no frame source");
  if (!(options_.frame_rate_hz > 0))
    throw std::invalid_argument("camera device: frame_rate_hz must be positive");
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
    specs.push_back({TransformName(body), ValidityWindow()});
  return specs;
}

CameraIntrinsics CameraDevice::intrinsics() const {
  std::lock_guard<std::mutex> lock(intrinsics_mutex_);
  return options_.intrinsics;
}

void CameraDevice::UseIntrinsics(CameraIntrinsics intrinsics) {
  std::lock_guard<std::mutex> lock(intrinsics_mutex_);
  next_intrinsics_ = std::move(intrinsics);
}

DeviceFrame CameraDevice::Process(const CameraImage& image) {
  {
    // Between frames, so that no frame mixes two calibrations.
    std::lock_guard<std::mutex> lock(intrinsics_mutex_);
    if (next_intrinsics_) {
      options_.intrinsics = std::move(*next_intrinsics_);
      next_intrinsics_.reset();
      roi_ = RoiScheduler(AlignedToDecimation(options_.roi, options_.detector.decimation),
                          options_.intrinsics, options_.bodies);
      size_mismatch_logged_ = false;
      OSTNAV_LOG_INFO("camera " << options_.name << ": new intrinsics in force (fx "
                                << options_.intrinsics.fx << ", fy " << options_.intrinsics.fy
                                << ")");
    }
  }
  DeviceFrame frame;
  frame.device = options_.name;
  const CameraIntrinsics& k = options_.intrinsics;
  if (k.width > 0 && (image.width != k.width || image.height != k.height)) {
    // Poses through the wrong calibration would look right and be wrong: never OK.
    if (!size_mismatch_logged_) {
      OSTNAV_LOG_ERROR("camera " << options_.name << ": frames are " << image.width << "x"
                                 << image.height << " but the intrinsics are for " << k.width << "x"
                                 << k.height << ": every body INVALID");
      size_mismatch_logged_ = true;
    }
    frame.host_receive_s = NowSeconds();
    ++frames_;
    for (const TagLayout& body : options_.bodies) {
      LiveSample sample;
      sample.transform_name = TransformName(body);
      sample.pose.timestamp_s = image.timestamp_s;
      sample.pose.status = PoseStatus::kInvalid;
      frame.samples.push_back(sample);
    }
    return frame;
  }
  const GrayImageView view{image.pixels.data(), image.width, image.height, image.width};
  const DetectionPlan plan = roi_.Plan(image.timestamp_s, image.width, image.height);
  const std::vector<TagDetection> tags =
      plan.full_frame ? DetectFullFrame(view) : detector_.DetectInRegions(view, plan.regions);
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
      if (sample.pose.ok()) {
        last_ok_[b] = sample.pose;
        std::lock_guard<std::mutex> lock(stats_mutex_);
        pixel_noise_.AddBodyPose(*pose);
      }
    }
    // Only trusted poses steer the regions; an ambiguous one may be the wrong flip.
    roi_.Observe(b, image.timestamp_s,
                 sample.pose.ok() ? std::optional<Rigid3>(sample.pose.transform) : std::nullopt);
    frame.samples.push_back(sample);
  }
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    roi_statistics_ = roi_.statistics();
  }
  return frame;
}

std::vector<TagDetection> CameraDevice::DetectFullFrame(const GrayImageView& view) {
  if (!finder_) return detector_.Detect(view);
  std::vector<PixelRegion> regions;
  const int align = roi_.options().alignment_px;
  const int margin = roi_.options().margin_px;
  for (const TagDetection& tag : finder_->Detect(view)) {
    double x0 = tag.corners_px[0].x(), x1 = x0, y0 = tag.corners_px[0].y(), y1 = y0;
    for (const Eigen::Vector2d& c : tag.corners_px) {
      x0 = std::min(x0, c.x());
      x1 = std::max(x1, c.x());
      y0 = std::min(y0, c.y());
      y1 = std::max(y1, c.y());
    }
    // Grown by the margin, the origin on the alignment grid (as the scheduler's regions).
    const int left = std::max(0, (static_cast<int>(std::floor(x0)) - margin) / align * align);
    const int top = std::max(0, (static_cast<int>(std::floor(y0)) - margin) / align * align);
    const int right = std::min(view.width, static_cast<int>(std::ceil(x1)) + margin + 1);
    const int bottom = std::min(view.height, static_cast<int>(std::ceil(y1)) + margin + 1);
    if (right > left && bottom > top) regions.push_back({left, top, right - left, bottom - top});
  }
  if (regions.empty()) return {};
  return detector_.DetectInRegions(view, MergeOverlappingRegions(std::move(regions)));
}

void CameraDevice::Start(DeviceFrameCallback callback) {
  if (thread_.joinable()) return;
  callback_ = std::move(callback);
  stop_ = false;
  running_ = true;
  last_frame_s_ = NowSeconds();
  thread_ = std::thread([this] { Run(); });
}

void CameraDevice::DeliverAllMissing(double time_s) {
  DeviceFrame last;
  last.device = options_.name;
  last.host_receive_s = time_s;
  for (const TagLayout& body : options_.bodies) {
    LiveSample sample;
    sample.transform_name = TransformName(body);
    sample.pose.status = PoseStatus::kMissing;
    sample.pose.timestamp_s = time_s;
    last.samples.push_back(sample);
  }
  for (std::optional<TimedPose>& pose : last_ok_) pose.reset();
  delivered_ok_ = false;
  callback_(last);
}

void CameraDevice::Run() {
  const double stall_s = ValidityWindow();
  while (!stop_) {
    std::optional<CameraImage> image;
    try {
      image = source_->Next();
    } catch (const std::exception& e) {
      // A frame the source could not convert: skipped, and the camera thread goes on.
      OSTNAV_LOG_WARNING("camera " << options_.name << ": frame source: " << e.what());
      std::this_thread::sleep_for(std::chrono::duration<double>(1.0 / options_.frame_rate_hz));
    }
    if (!image) {
      const double now = NowSeconds();
      if (source_->Finished()) {
        OSTNAV_LOG_INFO("camera " << options_.name << ": the source has ended"
                                  << (source_->Status().empty() ? "" : ": ") << source_->Status());
        if (delivered_ok_) DeliverAllMissing(now);
        break;
      }
      // No frame for two periods: say so now rather than let the poses age out one by one.
      if (delivered_ok_ && now - last_frame_s_ > stall_s) {
        OSTNAV_LOG_WARNING("camera " << options_.name << ": no frame for " << now - last_frame_s_
                                     << " s, every body MISSING: " << source_->Status());
        // Stamped just after the last frame's exposure, not now: the next frame, exposed before
        // now, must still be newer than this MISSING in the repository.
        DeliverAllMissing(last_exposure_s_ + 1e-6);
      }
      continue;
    }
    last_frame_s_ = NowSeconds();
    last_exposure_s_ = image->timestamp_s;
    {
      std::lock_guard<std::mutex> lock(observer_mutex_);
      if (image_observer_) image_observer_(*image);
    }
    DeviceFrame frame;
    try {
      frame = Process(*image);
    } catch (const std::exception& e) {
      // A malformed frame (zero size, say) is skipped, never the end of the camera thread.
      OSTNAV_LOG_WARNING("camera " << options_.name << ": frame skipped: " << e.what());
      continue;
    }
    for (const LiveSample& s : frame.samples)
      if (s.pose.ok()) delivered_ok_ = true;
    callback_(frame);
  }
  running_ = false;
}

void CameraDevice::SetImageObserver(ImageObserver observer) {
  std::lock_guard<std::mutex> lock(observer_mutex_);
  image_observer_ = std::move(observer);
}

void CameraDevice::Stop() {
  if (!thread_.joinable()) return;
  stop_ = true;
  thread_.join();
  running_ = false;
  // The last word on every body: not tracked any more.
  if (delivered_ok_ && callback_) DeliverAllMissing(NowSeconds());
}

PixelNoiseEstimate CameraDevice::MeasuredPixelNoise() const {
  std::lock_guard<std::mutex> lock(stats_mutex_);
  return pixel_noise_.Estimate();
}

std::string CameraDevice::Health() const {
  std::ostringstream text;
  const std::uint64_t frames = frames_;
  text << (running_ ? "running" : "stopped") << ", " << frames << " frames";
  if (frames > 0) {
    text << ", " << std::fixed << std::setprecision(1)
         << static_cast<double>(tags_seen_) / static_cast<double>(frames) << " tags per frame";
    std::lock_guard<std::mutex> lock(stats_mutex_);
    if (options_.roi.enabled && roi_statistics_.frames > 0) {
      text << ", " << roi_statistics_.full_frames << " full-frame searches, regions "
           << std::setprecision(0) << 100.0 * roi_statistics_.region_pixel_fraction
           << " % of the image";
    }
    text << "; corner noise " << DescribePixelNoise(pixel_noise_.Estimate()) << ", configured "
         << std::setprecision(3) << options_.pose.tag.sigma_px << " px";
  }
  if (size_mismatch_logged_) text << "; frame size differs from the intrinsics' (poses INVALID)";
  const std::string status = source_->Status();
  if (!status.empty()) text << "; source: " << status;
  return text.str();
}

}  // namespace ostnav::server
