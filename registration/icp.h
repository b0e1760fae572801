#pragma once
// Iterative closest point: the rigid transform PointsToSurface that puts points collected on an
// anatomy (e.g. with a tracked stylus, in the patient reference frame) onto the surface model of
// that anatomy (a triangle mesh in the image frame), starting from an initial estimate (e.g. from
// paired fiducials or anatomical landmarks).
//
// Two phases, as the reference measurements on skin surfaces suggest (shared/ref/icp-measured.md):
//  1. coarse: trimmed least squares. Correspondences farther than a gate are ignored and the
//     farthest `trim_fraction` of the rest are dropped; the gate starts wide (20 mm) and shrinks
//     with the inlier RMS as the registration converges. Its poses are Anderson-accelerated
//     (AA-ICP): it crawls linearly, and the extrapolation saves an iteration or two.
//  2. fine: iteratively reweighted least squares with a robust kernel (Tukey by default) whose
//     scale follows the residuals, which rejects outliers smoothly and reaches the noise floor.
//     Robust kernels narrow the basin of convergence, hence only once the coarse phase converged.
// Each iteration finds the exact closest point on the triangles (ClosestPointTree; while the coarse
// steps are still millimetres, a point at most 1.5 times as far will do) and solves the
// linearised point-to-plane (or point-to-point) problem: 6x6 normal equations, solved with LDLT,
// about the centroid of the points, with the rotation scaled by the points' RMS radius so that the
// condition number compares like with like. When the surface leaves a direction unconstrained
// (a plane, a cylinder, a sphere) the registration stops and says which direction.

#include "core/rigid_transform.h"
#include "registration/closest_point.h"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace ostnav::registration {

enum class IcpMetric { kPointToPlane, kPointToPoint };
enum class RobustKernel { kNone, kHuber, kTukey };

struct IcpOptions {
  IcpMetric metric = IcpMetric::kPointToPlane;
  int max_iterations = 100;  // both phases together

  // Coarse phase. After each iteration the gate becomes
  //   clamp(gate_rms_multiple * inlier RMS, min_gate_mm, current gate).
  double initial_gate_mm = 20;
  double min_gate_mm = 2;
  double gate_rms_multiple = 4;
  double trim_fraction = 0.1;  // of the gated correspondences, per iteration
  // The coarse phase uses at most this many of the points (evenly spaced through the input; 0:
  // all): it only has to reach the basin of the fine phase, which uses every point.
  int coarse_max_points = 150;
  // While the coarse steps are large (the first iteration, and after any step over 10 times the
  // coarse phase's stopping tolerance), a step of millimetres needs no exact nearest triangle: its
  // closest points may be up to 1 + this times as far as the nearest (an approximate search,
  // ClosestPointTree::ApproximatelyClosestWithin: 15 % less time per registration from 10 deg /
  // 10 mm, bench/icp_bench.cc). The coarse phase's last iterations and the fine phase are exact.
  // 0: exact throughout.
  double coarse_relative_error = 0.5;

  // Fine phase, on all the points. With kNone it stays trimmed least squares (no kernel).
  RobustKernel kernel = RobustKernel::kTukey;
  // Tukey's c or Huber's k in mm. 0: from the residuals in each iteration, 4.685 (Tukey) or 1.345
  // (Huber) times the robust standard deviation 1.4826 * median(|residual|).
  double kernel_scale_mm = 0;

  // The fine phase has converged when an iteration rotates by less than this and moves the
  // points' centroid by less than this; the coarse phase stops at 10 times these. Tied to the
  // noise floor of a registration of 1,000 points with 0.25 mm noise on a face (about 0.055 deg
  // and 0.033 mm): the fine phase shrinks its steps about 6-fold per iteration, so what is left
  // after the last step is about a fifth of it, 0.002 deg and 0.002 mm.
  double rotation_tolerance_rad = 1.5e-4;  // 0.009 deg
  double translation_tolerance_mm = 1e-2;

  // Smallest / largest eigenvalue of the scaled normal equations below this: a direction is not
  // constrained by the surface.
  double min_eigenvalue_ratio = 1e-4;
  // Fewer inliers than this fraction of the points (or than 6) at the end: not converged.
  double min_inlier_fraction = 0.5;
};

// Extra point pairs that every iteration must also fit, as point-to-point terms of weight
// `weight` each (relative to 1 for a surface point): e.g. fiducials in combined registration.
struct IcpAnchors {
  std::vector<Eigen::Vector3d> in_points_frame;
  std::vector<Eigen::Vector3d> in_surface_frame;
  double weight = 0;
};

enum class IcpStop {
  kConverged,      // both phases converged with enough inliers
  kMaxIterations,  // still moving after max_iterations
  kTooFewInliers,  // fewer than 6, or fewer than min_inlier_fraction, points fit the surface
  kUnconstrained,  // the surface under the points leaves a direction undetermined
};
const char* ToString(IcpStop stop);

struct IcpResult {
  Rigid3 points_to_surface = Rigid3::Identity();
  bool converged = false;
  IcpStop stop = IcpStop::kMaxIterations;
  std::string message;  // why it stopped, in words

  // At the final pose:
  std::vector<double> distances_mm;  // every point's distance to the surface
  std::vector<bool> inliers;         // within the final gate and with non-zero kernel weight
  int inlier_count = 0;
  double rms_mm = 0;  // RMS distance of the inliers to the surface

  int iterations = 0;         // both phases
  int coarse_iterations = 0;  // of which in the trimmed phase
};

// Throws RefusedInput for fewer than 6 points, a non-finite point or initial pose, invalid
// options, or anchors whose two lists differ in length or hold non-finite points.
IcpResult RegisterPointsToSurface(const std::vector<Eigen::Vector3d>& points,
                                  const ClosestPointTree& surface,
                                  const Rigid3& initial_points_to_surface,
                                  const IcpOptions& options = {}, const IcpAnchors& anchors = {});

}  // namespace ostnav::registration
