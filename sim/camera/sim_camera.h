#pragma once
// A simulated camera: the true pinhole intrinsics and lens distortion of the virtual operating
// room's camera. (The server's calibrated model, server/devices/camera/camera_intrinsics.h, is a
// separate type on purpose: it is an estimate of this one, read from a calibration file.)
//
// Pixel convention: OpenCV's, the centre of the top-left pixel is (0, 0). Distortion: OpenCV's
// coefficients in its order (k1, k2, p1, p2[, k3[, k4, k5, k6]]).

#include <vector>

namespace ostnav::sim {

struct SimCamera {
  int width = 640;
  int height = 480;
  double fx = 600, fy = 600;  // focal lengths (px)
  double cx = 319.5, cy = 239.5;
  std::vector<double> distortion;  // empty: none
};

// A 1920x1080 webcam-like camera (fx = fy = 1400 px) with mild barrel distortion (k1 = -0.02,
// k2 = 0.01: about 12 px at the image corners).
SimCamera MakeHdWebcam();

}  // namespace ostnav::sim
