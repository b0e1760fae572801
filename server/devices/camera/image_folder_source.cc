#include "server/devices/camera/image_folder_source.h"

#include "core/clock.h"
#include "core/logging.h"
#include "server/devices/camera/opencv_frame.h"

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cctype>
#include <set>
#include <sstream>

namespace ostnav::server {
namespace {

namespace fs = std::filesystem;

bool IsImageFile(const fs::path& path) {
  static const std::set<std::string> kExtensions = {".png", ".jpg", ".jpeg", ".bmp",
                                                    ".pgm", ".ppm", ".tif",  ".tiff"};
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return kExtensions.count(extension) > 0;
}

}  // namespace

ImageFolderSource::ImageFolderSource(ImageFolderSourceOptions options)
    : options_(std::move(options)), pacer_(options_.rate_hz) {
  if (!(options_.rate_hz > 0))
    throw CameraSourceError("image folder " + options_.folder.string() +
                            ": rate_hz must be positive");
  std::error_code error;
  fs::directory_iterator it(options_.folder, error);
  if (error)
    throw CameraSourceError("image folder " + options_.folder.string() +
                            ": cannot be read: " + error.message());
  for (const fs::directory_entry& entry : it)
    if (entry.is_regular_file(error) && IsImageFile(entry.path())) files_.push_back(entry.path());
  std::sort(files_.begin(), files_.end(),
            [](const fs::path& a, const fs::path& b) { return a.filename() < b.filename(); });
  if (files_.empty())
    throw CameraSourceError("image folder " + options_.folder.string() +
                            ": holds no image (.png, .jpg, .bmp, .pgm, .tif)");
}

std::string ImageFolderSource::Status() const {
  std::ostringstream text;
  text << (finished_ ? "ended" : "playing") << " " << options_.folder.string() << ": " << delivered_
       << " of " << files_.size() << " images delivered at " << options_.rate_hz << " Hz";
  if (skipped_ > 0) text << ", " << skipped_ << " unreadable skipped";
  return text.str();
}

std::optional<CameraImage> ImageFolderSource::Next() {
  if (finished_) return std::nullopt;
  if (next_ >= files_.size()) {
    if (!options_.loop) {
      finished_ = true;
      return std::nullopt;
    }
    next_ = 0;
  }
  const fs::path& file = files_[next_++];
  const cv::Mat image = cv::imread(file.string(), cv::IMREAD_UNCHANGED);
  pacer_.Wait();  // an unreadable image keeps its slot, so the pace stays the file's
  if (image.empty() || image.depth() != CV_8U) {
    ++skipped_;
    OSTNAV_LOG_WARNING("camera source: " << file.string()
                                         << " is not an 8-bit image OpenCV can read; skipped");
    if (skipped_ == static_cast<long>(files_.size()) && delivered_ == 0) finished_ = true;
    return std::nullopt;
  }
  ++delivered_;
  return ToCameraImage(image, NowSeconds());
}

}  // namespace ostnav::server
