#pragma once
// Frames from a video file (any container and codec OpenCV's video I/O reads: MJPG .avi always),
// converted to grey, paced at the file's own frame rate and stamped with the process clock when
// delivered. At the end the source finishes, or starts over when looping.

#include "server/devices/camera/camera_device.h"
#include "server/devices/camera/frame_pacer.h"

#include <atomic>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>

namespace ostnav::server {

struct VideoFileSourceOptions {
  std::filesystem::path file;
  bool loop = false;
  double fallback_rate_hz = 30;  // when the file does not say its frame rate
};

class VideoFileSource : public CameraFrameSource {
 public:
  // Opens the file. Throws CameraSourceError naming the file when it cannot be read as a video
  // (a file that is there but is not a video will not become one).
  explicit VideoFileSource(VideoFileSourceOptions options);
  ~VideoFileSource() override;

  std::optional<CameraImage> Next() override;
  bool Finished() const override { return finished_; }
  std::string Status() const override;

  double rate_hz() const { return 1.0 / pacer_.period_s(); }

 private:
  struct Capture;  // cv::VideoCapture (video_file_source.cc)
  VideoFileSourceOptions options_;
  std::unique_ptr<Capture> capture_;
  FramePacer pacer_;
  std::atomic<bool> finished_{false};
  std::atomic<long> frames_{0};
  std::atomic<long> passes_{0};
};

}  // namespace ostnav::server
