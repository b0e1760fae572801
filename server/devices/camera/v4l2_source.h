#pragma once
// Frames from a camera on this machine through OpenCV's V4L2 capture (/dev/video0), converted
// to grey and stamped with the process clock when they arrive.
//
// A camera that cannot be opened, or that stops delivering (unplugged), is not the end: the
// source releases it, says why in Status(), and tries again on the ReconnectSchedule; after
// max_attempts failures in a row it gives up and Finished() becomes true. Every attempt that
// fails is logged (the first few, then every tenth).

#include "server/devices/camera/camera_device.h"
#include "server/devices/camera/reconnect_schedule.h"

#include <memory>
#include <mutex>
#include <string>

namespace ostnav::server {

struct V4l2SourceOptions {
  std::string device = "/dev/video0";
  int width = 0;  // 0: the camera's own size
  int height = 0;
  double fps = 0;  // 0: the camera's own rate
  ReconnectOptions reconnect;
};

class V4l2Source : public CameraFrameSource {
 public:
  // Does not open the camera yet: the first Next() does (so a missing camera never stops the
  // server from starting).
  explicit V4l2Source(V4l2SourceOptions options);
  ~V4l2Source() override;

  std::optional<CameraImage> Next() override;
  bool Finished() const override;
  std::string Status() const override;

  // Opens the camera now; the reason it cannot, or empty when it is open.
  std::string TryOpen();

 private:
  struct Capture;  // cv::VideoCapture (v4l2_source.cc)
  void SetStatus(std::string status);
  void Failed(const std::string& reason);

  V4l2SourceOptions options_;
  std::unique_ptr<Capture> capture_;
  ReconnectSchedule schedule_;
  mutable std::mutex mutex_;
  std::string status_;
  bool gave_up_ = false;  // under mutex_
};

}  // namespace ostnav::server
