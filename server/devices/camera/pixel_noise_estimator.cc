#include "server/devices/camera/pixel_noise_estimator.h"

#include <cmath>
#include <cstdio>

namespace ostnav::server {
namespace {

// The p-quantile of chi-square with nu degrees of freedom by Wilson and Hilferty's cube-root
// normal approximation (relative error under 1e-3 for nu above 20; the estimator is only called
// usable far above that). z is the standard normal quantile of p.
double ChiSquareQuantile(double nu, double z) {
  const double a = 2.0 / (9.0 * nu);
  const double c = 1.0 - a + z * std::sqrt(a);
  return nu * c * c * c;
}

constexpr double kZ975 = 1.959963984540054;  // standard normal 97.5 % quantile

}  // namespace

void PixelNoiseEstimator::AddFit(int corner_count, double rms_px) {
  if (corner_count < 4 || !std::isfinite(rms_px) || rms_px < 0) return;
  sum_squares_px2_ += corner_count * rms_px * rms_px;
  degrees_of_freedom_ += 2.0 * corner_count - 6.0;
  ++fits_;
}

void PixelNoiseEstimator::AddBodyPose(const BodyPose& pose) {
  if (pose.ambiguous) return;
  AddFit(4 * static_cast<int>(pose.tag_ids.size()), pose.reprojection_px);
}

PixelNoiseEstimate PixelNoiseEstimator::Estimate() const {
  PixelNoiseEstimate estimate;
  estimate.degrees_of_freedom = degrees_of_freedom_;
  estimate.fits = fits_;
  if (degrees_of_freedom_ <= 0) return estimate;
  const double nu = degrees_of_freedom_;
  const double variance = sum_squares_px2_ / nu;
  estimate.sigma_px = std::sqrt(variance);
  // sum_squares / sigma^2 ~ chi-square(nu): sigma^2 lies in [ss / q(0.975), ss / q(0.025)].
  const double upper_q = ChiSquareQuantile(nu, kZ975);
  const double lower_q = ChiSquareQuantile(nu, -kZ975);
  estimate.low_px = std::sqrt(sum_squares_px2_ / upper_q);
  estimate.high_px = lower_q > 0 ? std::sqrt(sum_squares_px2_ / lower_q) : INFINITY;
  estimate.usable = nu >= kMinDegreesOfFreedom;
  return estimate;
}

std::string DescribePixelNoise(const PixelNoiseEstimate& estimate) {
  char text[160];
  if (!estimate.usable) {
    std::snprintf(text, sizeof text, "not measured yet (%.0f dof, need %.0f)",
                  estimate.degrees_of_freedom, PixelNoiseEstimator::kMinDegreesOfFreedom);
  } else {
    std::snprintf(text, sizeof text, "%.3f px (95 %% %.3f-%.3f, %.0f dof from %d fits)",
                  estimate.sigma_px, estimate.low_px, estimate.high_px, estimate.degrees_of_freedom,
                  estimate.fits);
  }
  return text;
}

}  // namespace ostnav::server
