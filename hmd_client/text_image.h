#pragma once
// Text as an image, drawn with OpenCV's Hershey fonts (cv::putText): the HUD, the banner and the
// numbers are rendered into small RGBA images and shown as textured quads.

#include <opencv2/core/mat.hpp>

#include <string>
#include <vector>

namespace ostnav::hmd {

struct TextStyle {
  cv::Scalar text_rgba{255, 255, 255, 255};
  cv::Scalar background_rgba{0, 0, 0, 0};  // transparent by default (black is see-through)
  double scale = 0.8;                      // Hershey simplex font scale (about 22 px per line)
  int thickness = 2;
  int margin_px = 8;
};

// An RGBA image `width_px` wide holding `lines` one under another, top-left aligned. The height
// is as many lines as given; lines too long for the width are clipped.
cv::Mat TextImage(const std::vector<std::string>& lines, int width_px, const TextStyle& style);

}  // namespace ostnav::hmd
