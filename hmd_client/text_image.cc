#include "hmd_client/text_image.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>

namespace ostnav::hmd {

cv::Mat TextImage(const std::vector<std::string>& lines, int width_px, const TextStyle& style) {
  constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
  int baseline = 0;
  const cv::Size glyph = cv::getTextSize("Hg", kFont, style.scale, style.thickness, &baseline);
  const int line_height = glyph.height + baseline + style.margin_px / 2;
  const int height = std::max(1, static_cast<int>(lines.size()) * line_height + style.margin_px);
  cv::Mat image(height, std::max(1, width_px), CV_8UC4, style.background_rgba);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const int y = style.margin_px / 2 + static_cast<int>(i) * line_height + glyph.height;
    cv::putText(image, lines[i], cv::Point(style.margin_px, y), kFont, style.scale, style.text_rgba,
                style.thickness, cv::LINE_AA);
  }
  return image;
}

}  // namespace ostnav::hmd
