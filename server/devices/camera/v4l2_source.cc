#include "server/devices/camera/v4l2_source.h"

#include "core/clock.h"
#include "core/logging.h"
#include "server/devices/camera/opencv_frame.h"

#include <opencv2/videoio.hpp>

#include <fcntl.h>
#include <unistd.h>
#include <cerrno>
#include <cstring>
#include <sstream>

namespace ostnav::server {

struct V4l2Source::Capture {
  cv::VideoCapture capture;
};

V4l2Source::V4l2Source(V4l2SourceOptions options)
    : options_(std::move(options)),
      capture_(std::make_unique<Capture>()),
      schedule_(options_.reconnect) {
  SetStatus("not opened yet: " + options_.device);
}

V4l2Source::~V4l2Source() = default;

void V4l2Source::SetStatus(std::string status) {
  std::lock_guard<std::mutex> lock(mutex_);
  status_ = std::move(status);
}

std::string V4l2Source::Status() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return status_;
}

bool V4l2Source::Finished() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return gave_up_;
}

std::string V4l2Source::TryOpen() {
  capture_->capture.release();
  // OpenCV only says that it failed; the system says why (no such device, permission denied).
  const int fd = ::open(options_.device.c_str(), O_RDWR | O_NONBLOCK);
  if (fd < 0) return "cannot open " + options_.device + ": " + std::strerror(errno);
  ::close(fd);
  if (!capture_->capture.open(options_.device, cv::CAP_V4L2))
    return "cannot open " + options_.device + " as a V4L2 camera";
  // Keep one buffered frame only: an old frame is a late pose.
  capture_->capture.set(cv::CAP_PROP_BUFFERSIZE, 1);
  if (options_.width > 0) {
    capture_->capture.set(cv::CAP_PROP_FRAME_WIDTH, options_.width);
    capture_->capture.set(cv::CAP_PROP_FRAME_HEIGHT, options_.height);
  }
  if (options_.fps > 0) capture_->capture.set(cv::CAP_PROP_FPS, options_.fps);
  std::ostringstream text;
  text << "streaming " << options_.device << " at "
       << capture_->capture.get(cv::CAP_PROP_FRAME_WIDTH) << "x"
       << capture_->capture.get(cv::CAP_PROP_FRAME_HEIGHT) << ", "
       << capture_->capture.get(cv::CAP_PROP_FPS) << " fps";
  SetStatus(text.str());
  OSTNAV_LOG_INFO("camera source: " << text.str());
  return "";
}

void V4l2Source::Failed(const std::string& reason) {
  capture_->capture.release();
  const double now = NowSeconds();
  schedule_.Failed(now);
  const int n = schedule_.failures();
  std::ostringstream text;
  text << reason;
  if (schedule_.GaveUp()) {
    text << "; gave up after " << n << " attempts";
    std::lock_guard<std::mutex> lock(mutex_);
    gave_up_ = true;
  } else {
    text << "; retry in " << schedule_.DelayFrom(now) << " s (attempt " << n + 1 << " of "
         << schedule_.max_attempts() << ")";
  }
  SetStatus(text.str());
  if (n <= 3 || n % 10 == 0 || schedule_.GaveUp()) {
    OSTNAV_LOG_WARNING("camera source: " << text.str());
  }
}

std::optional<CameraImage> V4l2Source::Next() {
  if (!capture_->capture.isOpened()) {
    if (schedule_.GaveUp()) return std::nullopt;
    if (!schedule_.Due(NowSeconds())) {
      schedule_.WaitForNext(0.1);
      return std::nullopt;
    }
    const std::string problem = TryOpen();
    if (!problem.empty()) {
      Failed(problem);
      return std::nullopt;
    }
    schedule_.Succeeded();
  }
  cv::Mat frame;
  if (!capture_->capture.read(frame) || frame.empty()) {
    OSTNAV_LOG_WARNING("camera source: " << options_.device << " stopped delivering frames");
    capture_->capture.release();
    schedule_.Lost(NowSeconds());
    SetStatus(options_.device + " stopped delivering frames; reconnecting");
    return std::nullopt;
  }
  return ToCameraImage(frame, NowSeconds());
}

}  // namespace ostnav::server
