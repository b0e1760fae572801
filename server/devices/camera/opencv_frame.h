#pragma once
// An OpenCV frame (grey, BGR or BGRA, 8 bits) as a CameraImage. For the .cc files of the sources
// that read frames through OpenCV (OpenCV stays out of the other headers).

#include "server/devices/camera/camera_device.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <stdexcept>
#include <string>

namespace ostnav::server {

// Throws CameraSourceError for an empty frame or one that is not 8-bit with 1, 3 or 4 channels.
inline CameraImage ToCameraImage(const cv::Mat& frame, double timestamp_s) {
  if (frame.empty()) throw CameraSourceError("empty frame");
  if (frame.depth() != CV_8U) throw CameraSourceError("frame is not 8 bits per channel");
  cv::Mat grey;
  if (frame.channels() == 1) {
    grey = frame;
  } else if (frame.channels() == 3) {
    cv::cvtColor(frame, grey, cv::COLOR_BGR2GRAY);
  } else if (frame.channels() == 4) {
    cv::cvtColor(frame, grey, cv::COLOR_BGRA2GRAY);
  } else {
    throw CameraSourceError("frame has " + std::to_string(frame.channels()) + " channels");
  }
  CameraImage image;
  image.width = grey.cols;
  image.height = grey.rows;
  image.timestamp_s = timestamp_s;
  image.pixels.resize(static_cast<std::size_t>(grey.cols) * grey.rows);
  for (int y = 0; y < grey.rows; ++y) {
    const std::uint8_t* row = grey.ptr<std::uint8_t>(y);
    std::copy(row, row + grey.cols,
              image.pixels.begin() + static_cast<std::ptrdiff_t>(y) * grey.cols);
  }
  return image;
}

}  // namespace ostnav::server
