#pragma once
// How an optical tracker measures a tool: it sees each marker with noise, then fits the tool's
// marker geometry to what it saw. The simulator does the same, so the pose noise (translation
// and orientation) follows from the marker noise and the tool's geometry, and the RMS fit error
// it reports is the quantity NDI reports in its replies.

#include "core/rigid_transform.h"

#include <Eigen/Core>

#include <random>
#include <vector>

namespace ostnav::sim {

struct MarkerMeasurement {
  Rigid3 measured_tool_to_tracker = Rigid3::Identity();
  double rms_error_mm = 0;  // RMS distance of the seen markers from the fitted geometry
  std::vector<Eigen::Vector3d> markers_in_tracker;  // as seen (with noise)
};

// Markers at tool_to_tracker * markers_in_tool, each displaced by isotropic Gaussian noise of
// 3D RMS marker_noise_rms_mm (per axis marker_noise_rms_mm / sqrt(3)), then the pose refitted
// by paired-point registration. Needs at least three non-collinear markers.
MarkerMeasurement MeasureTool(const std::vector<Eigen::Vector3d>& markers_in_tool,
                              const Rigid3& tool_to_tracker, double marker_noise_rms_mm,
                              std::mt19937_64& rng);

}  // namespace ostnav::sim
