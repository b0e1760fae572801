#include "sim/tracker_model.h"

#include <cmath>
#include <stdexcept>

namespace ostnav::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

}  // namespace

bool MeasurementVolume::Contains(const Eigen::Vector3d& p) const {
  const double z = p.z();
  if (z > front_z_mm) return false;
  if (shape == VolumeShape::kVicra) {
    if ((p - Eigen::Vector3d(0, 0, back_centre_z_mm)).norm() > back_radius_mm &&
        z < back_centre_z_mm) {
      return false;
    }
    if (z < back_z_mm) return false;
    const double depth = -z;
    const double half_width = half_baseline_mm + depth * std::tan(top_half_angle_deg * kPi / 180);
    const double half_height = depth * std::tan(side_half_angle_deg * kPi / 180);
    return std::abs(p.y()) <= half_width && std::abs(p.x()) <= half_height;
  }
  if (z < back_z_mm) return false;
  const double behind_knee = knee_z_mm - z;  // > 0 deeper than the knee
  const double half_width = behind_knee >= 0 ? knee_half_width_mm + width_slope_back * behind_knee
                                             : knee_half_width_mm + width_slope_front * behind_knee;
  const double half_height = knee_half_height_mm + height_slope * behind_knee;
  return std::abs(p.y()) <= half_width && std::abs(p.x()) <= half_height;
}

TrackerModel VicraModel() {
  TrackerModel m;
  m.name = "vicra";
  m.firmware = "Polaris Vicra Rev 007.004";
  m.frame_rate_hz = 20;
  m.volume.shape = VolumeShape::kVicra;
  m.volume.front_z_mm = -557;
  m.volume.back_z_mm = -1336;
  m.marker_noise_rms_mm = 0.25;
  return m;
}

TrackerModel SpectraModel() {
  TrackerModel m;
  m.name = "spectra";
  m.firmware = "Polaris Spectra Rev 006.001";
  m.frame_rate_hz = 60;
  m.volume.shape = VolumeShape::kPyramid;
  m.marker_noise_rms_mm = 0.25;
  return m;
}

TrackerModel VegaModel(double frame_rate_hz) {
  TrackerModel m = SpectraModel();
  m.name = "vega";
  m.firmware = "Polaris Vega 008";
  m.frame_rate_hz = frame_rate_hz;
  m.marker_noise_rms_mm = 0.12;
  return m;
}

TrackerModel TrackerModelByName(const std::string& name) {
  if (name == "vicra") return VicraModel();
  if (name == "spectra") return SpectraModel();
  if (name == "vega") return VegaModel();
  throw std::invalid_argument("unknown tracker model '" + name + "' (known: vicra, spectra, vega)");
}

VolumeState ClassifyMarkers(const MeasurementVolume& volume,
                            const std::vector<Eigen::Vector3d>& markers_in_tracker,
                            int minimum_markers) {
  int inside = 0;
  for (const Eigen::Vector3d& m : markers_in_tracker) inside += volume.Contains(m) ? 1 : 0;
  if (inside == 0) return VolumeState::kOutside;
  if (inside < minimum_markers) return VolumeState::kPartiallyOutside;
  return VolumeState::kInside;
}

}  // namespace ostnav::sim
