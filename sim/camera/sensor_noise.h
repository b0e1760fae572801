#pragma once
// Gaussian sensor noise added to a rendered 8-bit image, fast enough for streaming cameras in
// real time: OpenCV's vectorised generator (cv::randn) instead of one std::normal_distribution
// draw per pixel (at 1280x720: about 2 ms instead of 19 ms of CPU). The streams render without
// the renderer's own noise and add it here; the image is then quantised twice (before and after
// the noise), which adds 1/12 grey level squared of variance: 2.02 instead of 2 grey levels RMS
// for sigma 2.

#include "sim/camera/tag_renderer.h"

namespace ostnav::sim {

// Adds N(0, sigma_grey^2) per pixel, rounds and clamps to 0..255. Replays with the same seed.
// sigma_grey 0 leaves the image as it is; a negative sigma throws std::invalid_argument.
void AddSensorNoise(GrayImage& image, double sigma_grey, unsigned seed);

}  // namespace ostnav::sim
