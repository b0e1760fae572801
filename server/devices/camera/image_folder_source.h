#pragma once
// Frames from a folder of images (.png, .jpg, .jpeg, .bmp, .pgm, .ppm, .tif, .tiff), taken in
// the order of their file names, paced at rate_hz and stamped with the process clock when
// delivered. An image that cannot be decoded is skipped and logged. At the end the source
// finishes, or starts over when looping.

#include "server/devices/camera/camera_device.h"
#include "server/devices/camera/frame_pacer.h"

#include <atomic>
#include <filesystem>
#include <string>
#include <vector>

namespace ostnav::server {

struct ImageFolderSourceOptions {
  std::filesystem::path folder;
  double rate_hz = 10;
  bool loop = false;
};

class ImageFolderSource : public CameraFrameSource {
 public:
  // Lists the folder. Throws CameraSourceError naming the folder when it cannot be read or
  // holds no image file.
  explicit ImageFolderSource(ImageFolderSourceOptions options);

  std::optional<CameraImage> Next() override;
  bool Finished() const override { return finished_; }
  std::string Status() const override;

  const std::vector<std::filesystem::path>& files() const { return files_; }

 private:
  ImageFolderSourceOptions options_;
  std::vector<std::filesystem::path> files_;  // sorted by name
  FramePacer pacer_;
  std::size_t next_ = 0;
  std::atomic<long> delivered_{0};
  std::atomic<long> skipped_{0};
  std::atomic<bool> finished_{false};
};

}  // namespace ostnav::server
