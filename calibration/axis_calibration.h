#pragma once
// Axis (spin) calibration and the tip frame of a pointer.
//
// Axis calibration: the direction of the tool's shaft, in the tool frame, from poses recorded
// while the tool spins about its shaft (shaft in a sleeve, or tip in a divot turned without
// tilting). If the shaft direction is a (tool frame), spinning keeps R_i a equal to one fixed
// direction b in the reference frame, so a minimises sum_i |R_i a - b|^2 = N - N |M a|^2 with
// M = mean R_i: a is the right singular vector of M with the largest singular value, and
// b = M a / |M a|.
// Why not IGSIO's smallest eigenvector of sum (R_rel - I)^T (R_rel - I) over consecutive relative
// rotations: consecutive poses differ by a few degrees, so each term carries as much noise as
// signal; the mean-rotation form weighs every pose against the common axis, does not depend on
// the order of the poses, and gives a per-pose error with a meaning (the wobble angle between
// R_i a and b, in degrees).
// Spin alone cannot tell the two ends of the shaft apart; the pivot tip does (ShaftTowardsMarkers).
//
// Tip frame (PLUS's StylusTipToStylus): origin at the tip; -Z points from the tip towards the
// marker origin (the tool origin); X is the tool's X axis made perpendicular to Z, or the tool's
// Y axis when the shaft is within 20 degrees of the tool's X axis; Y = Z x X.

#include "core/timed_pose.h"

#include <Eigen/Core>

#include <cstddef>
#include <vector>

namespace ostnav::calibration {

struct AxisOptions {
  int min_usable_poses = 10;
  // Refused below this total turn about the shaft: with little spin, the shaft direction is
  // confused with the other axes.
  double min_spin_deg = 30.0;
  // Refused above this RMS wobble: the rotations do not share a common axis (the shaft tilted).
  double max_wobble_rms_deg = 2.0;
};

struct AxisResult {
  // Unit shaft direction in the tool frame; its sign is arbitrary (see ShaftTowardsMarkers).
  Eigen::Vector3d shaft_in_tool = Eigen::Vector3d::UnitZ();
  // The fixed spin axis in the reference frame: R_i * shaft_in_tool for a perfect spin.
  Eigen::Vector3d shaft_in_reference = Eigen::Vector3d::UnitZ();
  // Per usable (OK) pose, in input order: its input index and the angle (deg) between
  // R_i * shaft_in_tool and shaft_in_reference.
  std::vector<std::size_t> pose_index;
  std::vector<double> wobble_deg;
  double wobble_rms_deg = 0;
  // Total angle turned about the shaft (deg), following the poses in input order.
  double spin_range_deg = 0;
  int usable_count = 0;
  int skipped_count = 0;  // input poses that were not OK
};

// Throws RefusedInput (with the reason) for: an OK pose that is not finite or not a rotation,
// fewer than min_usable_poses OK poses, less spin than min_spin_deg, wobble above
// max_wobble_rms_deg. Non-OK poses are skipped and counted.
AxisResult CalibrateAxis(const std::vector<TimedPose>& stylus_to_reference,
                         const AxisOptions& options = {});

// The shaft direction (any sign) turned to point from the tip towards the marker (tool) origin,
// i.e. along -tip_in_tool. Throws RefusedInput if the tip is within 1 mm of the tool origin or
// the shaft is within 10 degrees of perpendicular to the tip-to-origin direction (no side wins).
Eigen::Vector3d ShaftTowardsMarkers(const Eigen::Vector3d& shaft_in_tool,
                                    const Eigen::Vector3d& tip_in_tool_mm);

// StylusTipToStylus from the pivot alone: the shaft is taken as the line from the tip to the tool
// origin. Throws RefusedInput if the tip is within 1 mm of the tool origin.
Rigid3 TipToToolFromPivot(const Eigen::Vector3d& tip_in_tool_mm);

// StylusTipToStylus from the pivot and a spin axis: -Z is the shaft, signed towards the markers.
Rigid3 TipToToolFromPivotAndAxis(const Eigen::Vector3d& tip_in_tool_mm,
                                 const Eigen::Vector3d& shaft_in_tool);

}  // namespace ostnav::calibration
