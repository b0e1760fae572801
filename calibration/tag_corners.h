#pragma once
// AprilTag corners in an image, for the calibration programs (aprilgrid boards, rig
// calibration), with the apriltag library. The server has its own detector
// (server/devices/camera/tag_detector.h) with regions and threads; calibration sits below the
// server and needs only full-frame detection at full accuracy (decimation 1, refined edges).
//
// Corners are in OpenCV's pixel convention (the library's +0.5 px offset removed), in the
// library's order: bottom-left, bottom-right, top-right, top-left of the printed tag
// (core/tag_layout.h's TagCornersInTag).

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace ostnav::calibration {

struct DetectedTag {
  int id = 0;
  std::array<Eigen::Vector2d, 4> corners_px;
  double decision_margin = 0;
};

// Detects the tags of `family` (tag36h11, tag25h9, tag16h5, tagStandard41h12) in a grey image
// (row-major, stride = width). Tags decoded with bit errors (hamming > 0) are dropped: a
// calibration needs certain ids. Throws std::invalid_argument for an unknown family or an empty
// image.
std::vector<DetectedTag> DetectTagCorners(const std::uint8_t* pixels, int width, int height,
                                          const std::string& family = "tag36h11",
                                          double decimation = 1.0);

}  // namespace ostnav::calibration
