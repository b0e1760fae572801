#pragma once
// Writes a stereo frame as PNG files: DIR/left.png, DIR/right.png and DIR/side_by_side.png.

#include <opencv2/core/mat.hpp>

#include <filesystem>
#include <stdexcept>

namespace ostnav::hmd {

class SnapshotError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// `side_by_side` is 2 * eye_width wide (StereoRenderer::ReadSideBySide). Creates `dir` if needed.
// Throws SnapshotError naming the file that cannot be written.
void WriteSnapshot(const cv::Mat& side_by_side, int eye_width, const std::filesystem::path& dir);

}  // namespace ostnav::hmd
