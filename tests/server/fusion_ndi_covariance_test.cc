// The covariance NDI poses carry (ndi/marker_fit_covariance.h) against the simulator's own
// measurement model (sim/marker_measurement.h: noisy markers refitted by paired-point
// registration): over many seeded fits the normalised estimation error squared is near 6, and
// the covariance follows the pose into the tracker frame.
#include "ndi/marker_fit_covariance.h"

#include "core/pose_covariance.h"
#include "core/rigid_transform.h"
#include "ndi/rom_file.h"
#include "sim/marker_measurement.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>

#include <cmath>
#include <random>
#include <string>
#include <vector>

namespace ostnav::ndi {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::vector<Eigen::Vector3d> ReferenceMarkers() {
  return LoadRomFile(std::string(OSTNAV_SHARED_DIR) + "/data/plus/NdiToolDefinitions/8700339.rom")
      .geometry.markers_mm;
}

TEST(MarkerFitCovariance, IsHonestForTheSimulatorsNoisyMarkerFits) {
  const std::vector<Eigen::Vector3d> markers = ReferenceMarkers();
  const double noise_rms_mm = 0.25;
  const MarkerFitCovariance fit(markers, noise_rms_mm);
  std::mt19937_64 rng(42);
  for (const Rigid3& tool_to_tracker :
       {FromRotationVector(Eigen::Vector3d(0, -kPi / 2, 0), Eigen::Vector3d(-40, -30, -900)),
        FromRotationVector(Eigen::Vector3d(0.3, 0.5, -0.2), Eigen::Vector3d(150, 80, -1400))}) {
    const PoseCovariance covariance = fit.InTracker(tool_to_tracker);
    const Eigen::LDLT<PoseCovariance> ldlt(covariance);
    const int trials = 3000;
    double nees = 0, position_sq = 0;
    for (int i = 0; i < trials; ++i) {
      const sim::MarkerMeasurement m =
          sim::MeasureTool(markers, tool_to_tracker, noise_rms_mm, rng);
      // T_true = Exp(xi) T_estimate.
      const PoseTangent error = Se3Log(tool_to_tracker * m.measured_tool_to_tracker.inverse());
      nees += error.dot(ldlt.solve(error)) / trials;
      position_sq +=
          (m.measured_tool_to_tracker.translation() - tool_to_tracker.translation()).squaredNorm() /
          trials;
    }
    const double predicted_position_sq =
        TransformedPointCovariance(tool_to_tracker, covariance, Eigen::Vector3d::Zero()).trace();
    std::printf("NEES %.3f (expected 6); origin RMS %.4f mm, predicted %.4f mm\n", nees,
                std::sqrt(position_sq), std::sqrt(predicted_position_sq));
    // The mean of 3000 chi-square(6) values has a standard deviation of 0.063.
    EXPECT_NEAR(nees, 6.0, 0.35);
    EXPECT_NEAR(std::sqrt(position_sq), std::sqrt(predicted_position_sq),
                0.05 * std::sqrt(predicted_position_sq));
  }
}

TEST(MarkerFitCovariance, RefusesWhatCannotBeFitted) {
  EXPECT_THROW(MarkerFitCovariance({{0, 0, 0}, {10, 0, 0}}, 0.25), std::invalid_argument);
  EXPECT_THROW(MarkerFitCovariance({{0, 0, 0}, {10, 0, 0}, {20, 0, 0}}, 0.25),
               std::invalid_argument);
  EXPECT_THROW(MarkerFitCovariance(ReferenceMarkers(), 0), std::invalid_argument);
  EXPECT_THROW(MarkerFitCovariance(ReferenceMarkers(), std::nan("")), std::invalid_argument);
}

}  // namespace
}  // namespace ostnav::ndi
