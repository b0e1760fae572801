#include "sim/marker_measurement.h"

#include "registration/paired_point.h"

#include <cmath>

namespace ostnav::sim {

MarkerMeasurement MeasureTool(const std::vector<Eigen::Vector3d>& markers_in_tool,
                              const Rigid3& tool_to_tracker, double marker_noise_rms_mm,
                              std::mt19937_64& rng) {
  std::normal_distribution<double> noise(0.0, marker_noise_rms_mm / std::sqrt(3.0));
  MarkerMeasurement m;
  m.markers_in_tracker.reserve(markers_in_tool.size());
  for (const Eigen::Vector3d& marker : markers_in_tool) {
    m.markers_in_tracker.push_back(tool_to_tracker * marker +
                                   Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
  }
  const registration::PairedPointResult fit =
      registration::RegisterPairedPoints(markers_in_tool, m.markers_in_tracker, {},
                                         registration::PairedPointOptions{.leave_one_out = false});
  m.measured_tool_to_tracker = fit.moving_to_fixed;
  m.rms_error_mm = fit.fre_mm;
  return m;
}

}  // namespace ostnav::sim
