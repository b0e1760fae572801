#pragma once
// Measures a camera's corner noise (the `pixel_noise_px` of the pose covariance,
// reprojection_covariance.h) from what the camera sees, without ground truth: the residual
// reprojection error of its pose fits, with the right degrees of freedom. A fit of N corners has
// 2N pixel coordinates and a 6-parameter pose, so
//   sigma_px^2 = sum over fits of (N * rms^2)  /  sum over fits of (2N - 6),
// an unbiased estimate when the corner errors are independent with variance sigma_px^2.
//
// Why residuals and not the spread of corners over frames of a still body: on rendered images
// most of a corner's error is a bias that stays while the view stays (the detector's edge fit on
// blurred, anti-aliased edges), and only about a third of its variance is noise from frame to
// frame. The spread sees only that third, so a covariance from it is about 1.8x too small in sd
// (pose NEES 15-60 instead of 6: dangerous); the residuals of a fit see the bias too, wherever
// the pose cannot absorb it (measured on renders at blur 0.5-2.5; the residual estimate's
// accuracy and the NEES it gives: tests/server/camera_pixel_noise_test.cc). What no residual sees
// is an error common to every corner (it looks like a principal point error). Fits of multi-tag
// bodies give 26 degrees of freedom per view of four tags, a single tag only 2.
//
//   PixelNoiseEstimator estimator;
//   for (each frame) if (pose && !pose->ambiguous) estimator.AddBodyPose(*pose);
//   const PixelNoiseEstimate e = estimator.Estimate();  // e.sigma_px, e.low_px, e.high_px

#include "server/devices/camera/body_pose.h"

#include <string>

namespace ostnav::server {

struct PixelNoiseEstimate {
  double sigma_px = 0;  // the estimate; 0 when there is nothing to estimate from
  // The 95 % confidence interval from the chi-square distribution of the residuals with
  // `degrees_of_freedom`. It counts the corners as independent; they are not quite (a tag's four
  // corners share its edges' bias), so read it as a lower bound on the uncertainty.
  double low_px = 0, high_px = 0;
  double degrees_of_freedom = 0;  // sum of (2N - 6) over the fits
  int fits = 0;
  // Enough to set a camera's pixel_noise_px from: at least kMinDegreesOfFreedom (the interval
  // is then within about +-10 % of the estimate).
  bool usable = false;
};

class PixelNoiseEstimator {
 public:
  static constexpr double kMinDegreesOfFreedom = 200;

  // A pose fit of `corner_count` corners (at least 4) with RMS reprojection error `rms_px` over
  // them. Fits with fewer corners or a non-finite error are ignored.
  void AddFit(int corner_count, double rms_px);
  // A body's pose (body_pose.h): its tags' four corners each. Ambiguous poses are ignored (the
  // fit may be the wrong flip, whose residual says nothing about the noise).
  void AddBodyPose(const BodyPose& pose);

  PixelNoiseEstimate Estimate() const;

 private:
  double sum_squares_px2_ = 0;  // sum of N * rms^2: the squared residuals of every coordinate
  double degrees_of_freedom_ = 0;
  int fits_ = 0;
};

// "0.064 px (95 % 0.062-0.066, 3120 dof from 120 fits)", or "not measured yet (N dof, need 200)".
std::string DescribePixelNoise(const PixelNoiseEstimate& estimate);

}  // namespace ostnav::server
