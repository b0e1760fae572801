#include "sim/camera/sensor_noise.h"

#include <opencv2/core.hpp>

#include <stdexcept>

namespace ostnav::sim {

void AddSensorNoise(GrayImage& image, double sigma_grey, unsigned seed) {
  if (!(sigma_grey >= 0)) throw std::invalid_argument("AddSensorNoise: sigma must be >= 0");
  if (sigma_grey == 0 || image.pixels.empty()) return;
  cv::Mat grey(image.height, image.width, CV_8U, image.pixels.data());
  cv::Mat noisy;
  grey.convertTo(noisy, CV_32F);
  cv::Mat noise(image.height, image.width, CV_32F);
  cv::RNG rng(seed == 0 ? 1 : seed);  // cv::RNG turns a zero state into a fixed one anyway
  rng.fill(noise, cv::RNG::NORMAL, 0.0, sigma_grey);
  noisy += noise;
  noisy.convertTo(grey, CV_8U);  // rounds and saturates, in place over image.pixels
}

}  // namespace ostnav::sim
