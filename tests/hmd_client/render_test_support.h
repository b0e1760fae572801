#pragma once
// Shared by the rendering tests: a display (Xvfb when DISPLAY is unset, started once per test
// process and stopped at exit), a hidden GL 3.3 window, and blob centroids of a rendered image.

#include "hmd_client/gl_window.h"
#include "hmd_client/virtual_display.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <Eigen/Core>

#include <memory>
#include <vector>

namespace ostnav::hmd::testing {

// A hidden window whose context stays current for the test. The first call in a process starts
// Xvfb if there is no display; it lives until the process exits.
inline std::unique_ptr<GlWindow> MakeHiddenWindow() {
  static std::unique_ptr<VirtualDisplay> display = VirtualDisplay::StartIfNoDisplay();
  GlWindowOptions options;
  options.visible = false;
  options.width = 64;
  options.height = 64;
  options.vsync = false;
  return std::make_unique<GlWindow>(options);
}

struct Blob {
  Eigen::Vector2d centroid;  // pixel coordinates, centres at integers (column, row)
  int area = 0;
};

// Connected regions of pixels brighter than `threshold` (any channel) in `bgr`, with their
// intensity-weighted centroids, largest first.
inline std::vector<Blob> FindBlobs(const cv::Mat& bgr, int threshold = 40) {
  cv::Mat gray;
  cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
  cv::Mat mask = gray > threshold;
  cv::Mat labels, stats, centroids;
  const int count = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
  std::vector<Blob> blobs;
  for (int label = 1; label < count; ++label) {
    double sum = 0, su = 0, sv = 0;
    const cv::Rect box(
        stats.at<int>(label, cv::CC_STAT_LEFT), stats.at<int>(label, cv::CC_STAT_TOP),
        stats.at<int>(label, cv::CC_STAT_WIDTH), stats.at<int>(label, cv::CC_STAT_HEIGHT));
    for (int v = box.y; v < box.y + box.height; ++v) {
      for (int u = box.x; u < box.x + box.width; ++u) {
        if (labels.at<int>(v, u) != label) continue;
        const double w = gray.at<unsigned char>(v, u);
        sum += w;
        su += w * u;
        sv += w * v;
      }
    }
    blobs.push_back({Eigen::Vector2d(su / sum, sv / sum), stats.at<int>(label, cv::CC_STAT_AREA)});
  }
  std::sort(blobs.begin(), blobs.end(),
            [](const Blob& a, const Blob& b) { return a.area > b.area; });
  return blobs;
}

}  // namespace ostnav::hmd::testing
