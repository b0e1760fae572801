#pragma once
// An AprilTag camera as a Device (server/devices/device.h): on its own thread it takes frames from
// a source (a real camera, a video, an image folder, a simulated camera), detects tags with its
// own detector, and delivers one pose per configured body: BodyToCamera ("ReferenceToCamera"),
// with the covariance from the reprojection Jacobian in TimedPose::covariance.
//
// Status per body and frame: OK when its pose was estimated and trusted; MISSING when no tag of
// the body was seen (or the fit was refused); INVALID when only one tag was seen and its flip
// could not be resolved (tag_pose.h). The previous OK pose of a body, if younger than
// previous_pose_max_age_s, helps resolve a single tag's flip.

#include "server/devices/camera/body_pose.h"
#include "server/devices/camera/camera_intrinsics.h"
#include "server/devices/camera/tag_detector.h"
#include "core/tag_layout.h"
#include "server/devices/device.h"

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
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

// Where frames come from. Next blocks until the next frame and must return within about one
// frame period; nullopt means no frame now (a timeout) and Finished() says whether more may come.
class CameraFrameSource {
 public:
  virtual ~CameraFrameSource() = default;
  virtual std::optional<CameraImage> Next() = 0;
  virtual bool Finished() const = 0;
};

struct CameraDeviceOptions {
  std::string name = "camera";          // the device's name in the device set
  std::string camera_frame = "Camera";  // transforms are <Body>To<camera_frame>
  CameraIntrinsics intrinsics;
  TagDetectorOptions detector;
  BodyPoseOptions pose;
  std::vector<TagLayout> bodies;
  double frame_rate_hz = 30;
  double previous_pose_max_age_s = 0.5;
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

 private:
  void Run();
  std::string TransformName(const TagLayout& body) const;

  CameraDeviceOptions options_;
  std::unique_ptr<CameraFrameSource> source_;
  TagDetector detector_;
  DeviceFrameCallback callback_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> running_{false};
  std::atomic<std::uint64_t> frames_{0};
  std::atomic<std::uint64_t> tags_seen_{0};
  std::vector<std::optional<TimedPose>> last_ok_;  // per body, for the flip and the last frame
  bool delivered_ok_ = false;
};

}  // namespace ostnav::server
