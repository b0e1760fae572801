#include "server/devices/camera/video_file_source.h"

#include "core/clock.h"
#include "core/logging.h"
#include "server/devices/camera/opencv_frame.h"

#include <opencv2/videoio.hpp>

#include <cmath>
#include <sstream>

namespace ostnav::server {

struct VideoFileSource::Capture {
  cv::VideoCapture capture;
};

namespace {

// FFmpeg reads nearly every container and codec; OpenCV's own MJPEG reader is the fallback. Other
// backends (GStreamer, image sequences) are not tried: they only add noise for a file that is
// not a video.
void Open(cv::VideoCapture& capture, const std::filesystem::path& file) {
  capture.release();
  std::error_code error;
  if (!std::filesystem::is_regular_file(file, error))
    throw CameraSourceError("video " + file.string() + ": no such file");
  if (capture.open(file.string(), cv::CAP_FFMPEG)) return;
  if (capture.open(file.string(), cv::CAP_OPENCV_MJPEG)) return;
  throw CameraSourceError("video " + file.string() +
                          ": cannot be read as a video (unknown container or codec)");
}

}  // namespace

VideoFileSource::VideoFileSource(VideoFileSourceOptions options)
    : options_(std::move(options)),
      capture_(std::make_unique<Capture>()),
      pacer_(options_.fallback_rate_hz) {
  Open(capture_->capture, options_.file);
  const double fps = capture_->capture.get(cv::CAP_PROP_FPS);
  if (std::isfinite(fps) && fps > 0.1 && fps < 1000) pacer_ = FramePacer(fps);
  cv::Mat first;
  if (!capture_->capture.read(first) || first.empty())
    throw CameraSourceError("video " + options_.file.string() + ": holds no frame");
  // Back to the start, so the first frame is delivered too.
  Open(capture_->capture, options_.file);
}

VideoFileSource::~VideoFileSource() = default;

std::string VideoFileSource::Status() const {
  std::ostringstream text;
  text << (finished_ ? "ended" : "playing") << " " << options_.file.string() << " at " << rate_hz()
       << " fps, " << frames_ << " frames";
  if (options_.loop) text << ", pass " << passes_ + 1;
  return text.str();
}

std::optional<CameraImage> VideoFileSource::Next() {
  if (finished_) return std::nullopt;
  cv::Mat frame;
  if (!capture_->capture.read(frame) || frame.empty()) {
    if (!options_.loop) {
      OSTNAV_LOG_INFO("camera source: end of " << options_.file.string() << " after " << frames_
                                               << " frames");
      finished_ = true;
      return std::nullopt;
    }
    ++passes_;
    try {
      Open(capture_->capture, options_.file);
    } catch (const CameraSourceError& e) {
      OSTNAV_LOG_WARNING("camera source: " << e.what());  // the file went away while looping
    }
    if (!capture_->capture.isOpened() || !capture_->capture.read(frame) || frame.empty()) {
      finished_ = true;
      return std::nullopt;
    }
  }
  pacer_.Wait();
  ++frames_;
  return ToCameraImage(frame, NowSeconds());
}

}  // namespace ostnav::server
