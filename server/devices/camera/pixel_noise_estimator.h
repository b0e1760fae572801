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
// is an error common to every corner (it looks like a principal point error; the covariance adds
// it apart, reprojection_covariance.h). Fits of multi-tag bodies give 26 degrees of freedom per
// view of four tags, a single tag only 2.
//
// The confidence interval. The corners of a view are not independent (a tag's four corners share
// its edges' bias, and views differ in distance, tilt and blur), and the frames of a body that
// stays still repeat one view's error, so counting every coordinate as an independent degree of
// freedom gives an interval far too narrow. Instead the fits are grouped into views (a body's
// fits whose pose stays within kSameViewMm and kSameViewDeg of the view's first are one view),
// and the interval comes from how much the views' own estimates spread: the ratio estimator's
// variance Var(R) = n / (n - 1) * sum_g (x_g - R d_g)^2 / (sum_g d_g)^2 over the n views g
// (x_g: squared residuals, d_g: degrees of freedom), read as a chi-square with the effective
// degrees of freedom nu = 2 R^2 / Var(R) (at most the nominal ones) and Student's t for the n - 1
// views it is estimated from. Its coverage over seeded repeats is in
// tests/server/camera_pixel_noise_test.cc.
//
//   PixelNoiseEstimator estimator;
//   for (each frame) if (pose && !pose->ambiguous) estimator.AddBodyPose(*pose);
//   const PixelNoiseEstimate e = estimator.Estimate();  // e.sigma_px, e.low_px, e.high_px

#include "server/devices/camera/body_pose.h"

#include <map>
#include <string>
#include <vector>

namespace ostnav::server {

struct PixelNoiseEstimate {
  double sigma_px = 0;  // the estimate; 0 when there is nothing to estimate from
  // The 95 % confidence interval from the spread between views (above); [0, inf] from fewer than
  // two views, which say nothing about it.
  double low_px = 0, high_px = 0;
  double degrees_of_freedom = 0;  // sum of (2N - 6) over the fits (nominal)
  // What the spread between the views supports (at most the nominal): the interval's.
  double effective_degrees_of_freedom = 0;
  int fits = 0;
  int views = 0;  // the distinct views the fits came from
  // Enough to set a camera's pixel_noise_px from: at least kMinDegreesOfFreedom nominal degrees
  // of freedom. How sure the value is, the interval says.
  bool usable = false;
};

class PixelNoiseEstimator {
 public:
  static constexpr double kMinDegreesOfFreedom = 200;
  // A body's fits are one view while its pose stays this near the view's first fit.
  static constexpr double kSameViewMm = 1.0;
  static constexpr double kSameViewDeg = 0.5;

  // A pose fit of `corner_count` corners (at least 4) with RMS reprojection error `rms_px` over
  // them, a view of its own. Fits with fewer corners or a non-finite error are ignored.
  void AddFit(int corner_count, double rms_px);
  // A body's pose (body_pose.h): its tags' four corners each; one view with the body's previous
  // fits while it stays still (above). Ambiguous poses are ignored (the fit may be the wrong
  // flip, whose residual says nothing about the noise).
  void AddBodyPose(const BodyPose& pose);

  PixelNoiseEstimate Estimate() const;

 private:
  // One view's sums: x = sum of N * rms^2 (the squared residuals), d = sum of (2N - 6).
  struct ViewSums {
    double x = 0, d = 0;
  };
  // A view still open: a body (by its tags seen) and where it was when the view began.
  struct OpenView {
    Rigid3 first_body_to_camera = Rigid3::Identity();
    ViewSums sums;
  };
  void AddClosedView(const ViewSums& view);

  // Closed views, as the sums the ratio estimator and its variance need.
  int closed_views_ = 0;
  double sum_x_ = 0, sum_d_ = 0, sum_xx_ = 0, sum_xd_ = 0, sum_dd_ = 0;
  std::map<std::vector<int>, OpenView> open_views_;  // by the tag ids of the fit
  int fits_ = 0;
};

// "0.064 px (95 % 0.058-0.071, 3120 dof from 120 fits in 40 views)", or "not measured yet (N dof,
// need 200)".
std::string DescribePixelNoise(const PixelNoiseEstimate& estimate);

}  // namespace ostnav::server
