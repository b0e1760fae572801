#pragma once
// The covariance of an optical tracker's pose of a passive tool, from the tool's marker geometry
// and the tracker's per-marker noise: the first-order covariance of the rigid least-squares fit
// of the markers, so NDI poses carry a 6x6 covariance like the cameras' poses do and the two can
// be fused by covariance (server/fusion.h).
//
// Model: the tracker sees marker i at y_i = T_true * p_i + n_i, n_i ~ N(0, s^2 I) isotropic with
// s = marker_noise_rms_mm / sqrt(3) per axis (the 3D RMS figure, as sim/tracker_model.h quotes
// it), and fits T to the seen markers. With the convention of core/timed_pose.h (T_true =
// Exp(xi) T, xi = [rotation; translation] in the tracker frame) the fit's information is
//   Lambda = sum_i J_i^T J_i / s^2,   J_i = d(Exp(xi) T p_i)/d xi = [-[T p_i]x, I],
// and the covariance is Lambda^-1. In the tool frame (a right perturbation) it is constant, so it
// is computed once per tool and carried to the tracker frame per pose by the adjoint.
//
// What it does not model: anisotropic noise (real trackers are worse along the viewing axis),
// markers hidden in a given frame (the fit then has fewer markers than the geometry), and the
// tracker's calibration bias. The RMS fit error NDI reports is a noisy check of s, not used here.

#include "core/rigid_transform.h"
#include "core/timed_pose.h"

#include <Eigen/Core>

#include <vector>

namespace ostnav::ndi {

class MarkerFitCovariance {
 public:
  // Throws std::invalid_argument for fewer than three markers, collinear markers (the rotation
  // about their line is not observable) or a noise that is not positive and finite.
  MarkerFitCovariance(const std::vector<Eigen::Vector3d>& markers_in_tool_mm,
                      double marker_noise_rms_mm);

  // The covariance of a fitted tool_to_tracker (left perturbation, in the tracker frame).
  PoseCovariance InTracker(const Rigid3& tool_to_tracker) const;
  // The same as a right perturbation in the tool frame: T_true = T * Exp(eta).
  const PoseCovariance& InTool() const { return in_tool_; }

 private:
  PoseCovariance in_tool_;
};

}  // namespace ostnav::ndi
