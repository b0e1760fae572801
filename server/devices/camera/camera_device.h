#pragma once
// An AprilTag camera as a Device (server/devices/device.h): on its own thread it takes frames from
// a source (a real camera, a video, an image folder, a simulated camera), detects tags with its
// own detector, and delivers one pose per configured body: BodyToCamera ("ReferenceToCamera"),
// with the covariance from the reprojection Jacobian in TimedPose::covariance.
//
// Validity window of every body's transform: two frame periods plus 50 ms for the detection.
//
// Most frames search only regions around the tracked bodies' tags, with a full-frame search every
// few frames (roi_scheduler.h). When the source delivers no frame for a validity window (a camera
// unplugged, a sender gone) or ends, every body is delivered MISSING at once, and Health says
// what the source reports.
//
// Status per body and frame: OK when its pose was estimated and trusted; MISSING when no tag of
// the body was seen (or the fit was refused); INVALID when only one tag was seen and its flip
// could not be resolved (tag_pose.h). The previous OK pose of a body, if younger than
// previous_pose_max_age_s, helps resolve a single tag's flip.

#include "core/tag_layout.h"
#include "server/devices/camera/body_pose.h"
#include "server/devices/camera/camera_intrinsics.h"
#include "server/devices/camera/pixel_noise_estimator.h"
#include "server/devices/camera/roi_scheduler.h"
#include "server/devices/camera/tag_detector.h"
#include "server/devices/device.h"

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace ostnav::server {

// One grey frame from a camera, stamped on the process clock at exposure (or arrival).
struct CameraImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> pixels;  // row-major, stride = width
  double timestamp_s = 0;
};

// A frame source that cannot be used (a video that cannot be read, a folder without images);
// the message names the source and the reason.
class CameraSourceError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Where frames come from (v4l2_source.h, video_file_source.h, image_folder_source.h,
// igtl_image_source.h). Next blocks until the next frame and must return within about one
// frame period; nullopt means no frame now (a timeout, a camera being reconnected) and
// Finished() says whether more may come. Status() may be called from any thread.
class CameraFrameSource {
 public:
  virtual ~CameraFrameSource() = default;
  virtual std::optional<CameraImage> Next() = 0;
  virtual bool Finished() const = 0;
  // What the source is doing, for Health: "streaming /dev/video0", "cannot open ...: retry in
  // 2 s (attempt 3 of 30)". Empty when there is nothing to say.
  virtual std::string Status() const { return {}; }
};

struct CameraDeviceOptions {
  std::string name = "camera";          // the device's name in the device set
  std::string camera_frame = "Camera";  // transforms are <Body>To<camera_frame>
  CameraIntrinsics intrinsics;
  TagDetectorOptions detector;
  BodyPoseOptions pose;
  std::vector<TagLayout> bodies;
  double frame_rate_hz = 30;
  // How long a pose stays valid after its exposure (and how long without a frame is a stall);
  // 0: two frame periods plus a detection allowance.
  double validity_s = 0;
  double previous_pose_max_age_s = 0.5;
  // Detection in regions around the tracked bodies' tags (roi_scheduler.h). Its alignment_px
  // is set from the detector's decimation.
  RoiSchedulerOptions roi;
};

class CameraDevice : public Device {
 public:
  // Throws std::invalid_argument for no bodies, a body tag in a family other than the
  // detector's, or bad detector options.
  CameraDevice(CameraDeviceOptions options, std::unique_ptr<CameraFrameSource> source);
  ~CameraDevice() override;

  const std::string& name() const override { return options_.name; }
  std::vector<LiveTransformSpec> LiveTransforms() const override;
  double FrameRateHz() const override { return options_.frame_rate_hz; }
  void Start(DeviceFrameCallback callback) override;
  void Stop() override;
  std::string Health() const override;
  bool Running() const override { return running_; }

  // One frame through detection and pose, without the thread (what the thread does per frame).
  DeviceFrame Process(const CameraImage& image);

  // Every frame the source delivers, before detection, goes to `observer` on the camera thread
  // (the camera calibration capture, server/capture/camera_calibration_capture.h, keeps the
  // latest). It must be quick. Replaces the previous observer; nullptr removes it, and once this
  // returns the previous one is not called any more.
  using ImageObserver = std::function<void(const CameraImage&)>;
  void SetImageObserver(ImageObserver observer);
  // The intrinsics in force (the capture's first guess of the board's tilt).
  CameraIntrinsics intrinsics() const;
  // New intrinsics (an accepted camera calibration), in force from the next frame: the regions
  // start again from a full-frame search. Intrinsics for another image size than the frames'
  // make every pose INVALID, as at start.
  void UseIntrinsics(CameraIntrinsics intrinsics);
  const RoiScheduler& roi() const { return roi_; }
  // The corner noise measured from this camera's own pose fits so far (pixel_noise_estimator.h),
  // to compare with the configured pose.tag.sigma_px; Health reports both.
  PixelNoiseEstimate MeasuredPixelNoise() const;

 private:
  void Run();
  std::string TransformName(const TagLayout& body) const;
  double ValidityWindow() const;  // options_.validity_s, or two periods plus an allowance
  // The tags of a full-frame plan: detector_ on the whole image, or finder_ then detector_ in
  // the regions around what it found.
  std::vector<TagDetection> DetectFullFrame(const GrayImageView& view);
  // Every body MISSING at time_s: when the source stalls or ends after OK poses, and on Stop.
  void DeliverAllMissing(double time_s);

  CameraDeviceOptions options_;
  std::unique_ptr<CameraFrameSource> source_;
  TagDetector detector_;
  // The full-frame finder at roi.search_decimation, when it is coarser than detector_'s.
  std::unique_ptr<TagDetector> finder_;
  RoiScheduler roi_;
  DeviceFrameCallback callback_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> running_{false};
  std::atomic<std::uint64_t> frames_{0};
  std::atomic<std::uint64_t> tags_seen_{0};
  std::vector<std::optional<TimedPose>> last_ok_;  // per body, for the flip and the last frame
  std::atomic<bool> delivered_ok_{false};          // since the last all-MISSING frame
  double last_frame_s_ = 0;     // process clock when the last frame arrived (device thread)
  double last_exposure_s_ = 0;  // its timestamp
  std::atomic<bool> size_mismatch_logged_{false};  // frames not of the intrinsics' size
  mutable std::mutex stats_mutex_;
  RoiStatistics roi_statistics_;         // a copy for Health, under stats_mutex_
  PixelNoiseEstimator pixel_noise_;      // every trusted body fit, under stats_mutex_
  mutable std::mutex intrinsics_mutex_;  // options_.intrinsics' writes and other threads' reads
  std::optional<CameraIntrinsics> next_intrinsics_;  // UseIntrinsics', under intrinsics_mutex_
  std::mutex observer_mutex_;
  ImageObserver image_observer_;  // under observer_mutex_
};

}  // namespace ostnav::server
