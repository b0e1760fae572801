// The simulated tracker's measurement: marker noise in, pose noise and RMS error out.
#include "sim/marker_measurement.h"

#include <gtest/gtest.h>

#include <cmath>

namespace ostnav::sim {
namespace {

// The 8700340 stylus's markers, as decoded from its .rom (ndi-combined-api.md section 8).
const std::vector<Eigen::Vector3d> kStylusMarkers = {
    {0, 0, 0}, {0, 0, 50}, {0, 25, 100}, {0, -25, 135}};

TEST(MeasureTool, WithoutNoiseIsExact) {
  std::mt19937_64 rng(1);
  const Rigid3 truth = FromRotationVector({0.3, -0.2, 1.0}, {10, 20, -900});
  const MarkerMeasurement m = MeasureTool(kStylusMarkers, truth, 0.0, rng);
  EXPECT_TRUE(m.measured_tool_to_tracker.isApprox(truth, 1e-12));
  EXPECT_NEAR(m.rms_error_mm, 0, 1e-9);
}

TEST(MeasureTool, MarkerNoisePropagatesToTheToolOrigin) {
  // For N markers with isotropic per-axis noise s, the fitted centroid has per-axis noise
  // s / sqrt(N); the origin (a marker here) is farther from the centroid, so its error is a bit
  // larger. The RMS fit error is about sqrt((N - 2) / N) * (3D marker RMS) (Fitzpatrick's FRE).
  std::mt19937_64 rng(42);
  const Rigid3 truth = FromRotationVector({0.3, -0.2, 1.0}, {10, 20, -900});
  const double marker_rms = 0.25;
  const int trials = 4000;
  double centroid_sq = 0, fre_sq = 0;
  Eigen::Vector3d centroid_in_tool = Eigen::Vector3d::Zero();
  for (const auto& marker : kStylusMarkers) centroid_in_tool += marker / 4.0;
  for (int i = 0; i < trials; ++i) {
    const MarkerMeasurement m = MeasureTool(kStylusMarkers, truth, marker_rms, rng);
    centroid_sq +=
        (m.measured_tool_to_tracker * centroid_in_tool - truth * centroid_in_tool).squaredNorm();
    fre_sq += m.rms_error_mm * m.rms_error_mm;
  }
  EXPECT_NEAR(std::sqrt(centroid_sq / trials), marker_rms / 2.0, 0.01);  // 3D RMS / sqrt(4)
  EXPECT_NEAR(std::sqrt(fre_sq / trials), marker_rms * std::sqrt(0.5), 0.01);
}

}  // namespace
}  // namespace ostnav::sim
