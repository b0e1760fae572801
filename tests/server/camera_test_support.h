#pragma once
// Shared by the camera tests: a simulated camera and the server's calibrated view of it (exact
// here), and small pose helpers.

#include "server/devices/camera/camera_intrinsics.h"
#include "server/devices/camera/tag_detector.h"
#include "sim/camera/tag_renderer.h"

#include <cmath>

namespace ostnav::camera_test {

// The 640x480 test camera with a webcam's mild barrel distortion.
inline sim::SimCamera TestCamera() {
  sim::SimCamera camera;
  camera.width = 640;
  camera.height = 480;
  camera.fx = 620;
  camera.fy = 618;
  camera.cx = 321.3;
  camera.cy = 238.7;
  camera.distortion = {-0.08, 0.05, 0.001, -0.0005, 0};
  return camera;
}

// What a perfect calibration of `camera` would say.
inline server::CameraIntrinsics IntrinsicsOf(const sim::SimCamera& camera) {
  server::CameraIntrinsics k;
  k.fx = camera.fx;
  k.fy = camera.fy;
  k.cx = camera.cx;
  k.cy = camera.cy;
  k.distortion = camera.distortion;
  k.width = camera.width;
  k.height = camera.height;
  return k;
}

inline server::GrayImageView View(const sim::GrayImage& image) {
  return {image.pixels.data(), image.width, image.height, image.width};
}

// A tag at distance_mm on the optical axis (shifted by offset), tilted by tilt_deg about an axis
// in the image plane at azimuth_deg.
inline Rigid3 TiltedPose(double distance_mm, double tilt_deg, double azimuth_deg,
                         const Eigen::Vector3d& offset_mm = Eigen::Vector3d::Zero()) {
  const double az = RadiansFromDegrees(azimuth_deg);
  const Eigen::Vector3d axis(std::cos(az), std::sin(az), 0);
  return FromRotationVector(axis * RadiansFromDegrees(tilt_deg),
                            Eigen::Vector3d(0, 0, distance_mm) + offset_mm);
}

inline double TranslationError(const Rigid3& a, const Rigid3& b) {
  return (a.translation() - b.translation()).norm();
}

inline double RotationErrorDeg(const Rigid3& a, const Rigid3& b) {
  return DegreesFromRadians(RotationAngleBetween(a.linear(), b.linear()));
}

}  // namespace ostnav::camera_test
