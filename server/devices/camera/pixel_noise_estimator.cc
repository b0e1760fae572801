#include "server/devices/camera/pixel_noise_estimator.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace ostnav::server {
namespace {

constexpr double kZ975 = 1.959963984540054;  // standard normal 97.5 % quantile

// The 97.5 % quantile of Student's t with nu degrees of freedom, by the Cornish-Fisher expansion
// about the normal one (within 1 % from nu = 2 on, 11 % low at nu = 1).
double StudentT975(double nu) {
  const double z = kZ975, z2 = z * z;
  const double g1 = z * (z2 + 1) / 4;
  const double g2 = z * ((5 * z2 + 16) * z2 + 3) / 96;
  const double g3 = z * (((3 * z2 + 19) * z2 + 17) * z2 - 15) / 384;
  const double g4 = z * ((((79 * z2 + 776) * z2 + 1482) * z2 - 1920) * z2 - 945) / 92160;
  return z + g1 / nu + g2 / (nu * nu) + g3 / (nu * nu * nu) + g4 / (nu * nu * nu * nu);
}

// The quantile of chi-square with nu degrees of freedom at the normal quantile z, by Wilson and
// Hilferty's cube-root normal approximation (relative error under 1e-3 for nu above 20). Zero
// when the approximation runs below zero (z far into the lower tail for a small nu).
double ChiSquareQuantile(double nu, double z) {
  const double a = 2.0 / (9.0 * nu);
  const double c = 1.0 - a + z * std::sqrt(a);
  return c > 0 ? nu * c * c * c : 0;
}

bool SameView(const Rigid3& a, const Rigid3& b) {
  return (a.translation() - b.translation()).norm() <= PixelNoiseEstimator::kSameViewMm &&
         DegreesFromRadians(RotationAngleBetween(a.linear(), b.linear())) <=
             PixelNoiseEstimator::kSameViewDeg;
}

}  // namespace

void PixelNoiseEstimator::AddClosedView(const ViewSums& view) {
  ++closed_views_;
  sum_x_ += view.x;
  sum_d_ += view.d;
  sum_xx_ += view.x * view.x;
  sum_xd_ += view.x * view.d;
  sum_dd_ += view.d * view.d;
}

void PixelNoiseEstimator::AddFit(int corner_count, double rms_px) {
  if (corner_count < 4 || !std::isfinite(rms_px) || rms_px < 0) return;
  AddClosedView({corner_count * rms_px * rms_px, 2.0 * corner_count - 6.0});
  ++fits_;
}

void PixelNoiseEstimator::AddBodyPose(const BodyPose& pose) {
  const int corner_count = 4 * static_cast<int>(pose.tag_ids.size());
  if (pose.ambiguous || corner_count < 4 || !std::isfinite(pose.reprojection_px) ||
      pose.reprojection_px < 0)
    return;
  const ViewSums fit{corner_count * pose.reprojection_px * pose.reprojection_px,
                     2.0 * corner_count - 6.0};
  ++fits_;
  auto open = open_views_.find(pose.tag_ids);
  if (open != open_views_.end() &&
      SameView(open->second.first_body_to_camera, pose.body_to_camera)) {
    open->second.sums.x += fit.x;
    open->second.sums.d += fit.d;
    return;
  }
  if (open != open_views_.end()) AddClosedView(open->second.sums);  // the body moved on
  open_views_[pose.tag_ids] = {pose.body_to_camera, fit};
}

PixelNoiseEstimate PixelNoiseEstimator::Estimate() const {
  // The open views count as they stand.
  int n = closed_views_;
  double sx = sum_x_, sd = sum_d_, sxx = sum_xx_, sxd = sum_xd_, sdd = sum_dd_;
  for (const auto& [tags, view] : open_views_) {
    ++n;
    sx += view.sums.x;
    sd += view.sums.d;
    sxx += view.sums.x * view.sums.x;
    sxd += view.sums.x * view.sums.d;
    sdd += view.sums.d * view.sums.d;
  }
  PixelNoiseEstimate estimate;
  estimate.degrees_of_freedom = sd;
  estimate.fits = fits_;
  estimate.views = n;
  if (sd <= 0) return estimate;
  const double r = sx / sd;  // sigma^2
  estimate.sigma_px = std::sqrt(r);
  estimate.usable = sd >= kMinDegreesOfFreedom;
  estimate.low_px = 0;
  estimate.high_px = INFINITY;
  if (n < 2 || r <= 0) return estimate;
  // sum_g (x_g - r d_g)^2, expanded into the running sums (never below 0 by rounding).
  const double spread = std::max(0.0, sxx - 2 * r * sxd + r * r * sdd);
  const double variance_r = n / (n - 1.0) * spread / (sd * sd);
  const double nu = variance_r > 0 ? std::min(sd, 2 * r * r / variance_r) : sd;
  estimate.effective_degrees_of_freedom = nu;
  // nu * r / sigma^2 ~ chi-square(nu): sigma^2 lies in [nu r / q(0.975), nu r / q(0.025)], the
  // quantiles widened by Student's t for the n - 1 views that nu itself is estimated from.
  const double t = StudentT975(n - 1.0);
  const double upper_q = ChiSquareQuantile(nu, t);
  const double lower_q = ChiSquareQuantile(nu, -t);
  estimate.low_px = std::sqrt(nu * r / upper_q);
  estimate.high_px = lower_q > 0 ? std::sqrt(nu * r / lower_q) : INFINITY;
  return estimate;
}

std::string DescribePixelNoise(const PixelNoiseEstimate& estimate) {
  char text[200];
  if (!estimate.usable) {
    std::snprintf(text, sizeof text, "not measured yet (%.0f dof, need %.0f)",
                  estimate.degrees_of_freedom, PixelNoiseEstimator::kMinDegreesOfFreedom);
  } else {
    std::snprintf(text, sizeof text, "%.3f px (95 %% %.3f-%.3f, %.0f dof from %d fits in %d views)",
                  estimate.sigma_px, estimate.low_px, estimate.high_px, estimate.degrees_of_freedom,
                  estimate.fits, estimate.views);
  }
  return text;
}

}  // namespace ostnav::server
