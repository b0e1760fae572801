#pragma once
// The optical trackers the virtual operating room can be: their frame rate, measurement volume
// and per-marker noise. Figures from ../shared/ref/ndi-combined-api.md section 6; the noise
// defaults are the commonly quoted RMS accuracies (marked unverified there), so they are
// configurable in scenarios.
//
// Tracker frame: origin at the position sensor, the volume along -z (NDI's convention), width
// along y and height along x.

#include <Eigen/Core>

#include <string>
#include <vector>

namespace ostnav::sim {

enum class VolumeShape {
  kVicra,    // front plane, a spherical back (centre z = -830, radius 506), sloped sides
  kPyramid,  // Spectra / Vega: front and back planes, sides whose slope changes at a knee
};

struct MeasurementVolume {
  VolumeShape shape = VolumeShape::kPyramid;
  double front_z_mm = -950;  // nearest plane (z is negative inside)
  double back_z_mm = -2400;  // farthest plane (pyramid) or deepest point (Vicra)
  // Vicra: the back is part of a sphere.
  double back_centre_z_mm = -830;
  double back_radius_mm = 506;
  // Pyramid: half width (y) and half height (x) at the knee depth, and the slopes of the sides
  // in front of and behind the knee (growth of the half size per mm of depth).
  double knee_z_mm = -1532;
  double knee_half_width_mm = 572;
  double knee_half_height_mm = 398;
  double width_slope_front = 0.56946;
  double width_slope_back = 0.24303;
  double height_slope = 0.29773;
  // Vicra: half width = half_baseline + depth * tan(top view half angle); half height from the
  // side-view half angle.
  double half_baseline_mm = 100;
  double top_half_angle_deg = 29.1;
  double side_half_angle_deg = 19.4;

  bool Contains(const Eigen::Vector3d& point_in_tracker) const;
};

struct TrackerModel {
  std::string name;           // "vicra", "spectra", "vega"
  std::string firmware;       // what VER reports as its freeze tag
  double frame_rate_hz = 20;  // measurement rate (the frame counter itself runs at 60 Hz)
  MeasurementVolume volume;
  double marker_noise_rms_mm = 0.25;  // 3D RMS per marker (per axis: this / sqrt(3))
};

TrackerModel VicraModel();
TrackerModel SpectraModel();
TrackerModel VegaModel(double frame_rate_hz = 60);
// "vicra", "spectra", "vega"; throws std::invalid_argument naming the known models.
TrackerModel TrackerModelByName(const std::string& name);

// Where a tool is, given its markers in the tracker frame and the number of markers its
// definition needs (NDI: partially out of volume = at least one but fewer than the minimum
// inside).
enum class VolumeState { kInside, kPartiallyOutside, kOutside };
VolumeState ClassifyMarkers(const MeasurementVolume& volume,
                            const std::vector<Eigen::Vector3d>& markers_in_tracker,
                            int minimum_markers);

}  // namespace ostnav::sim
