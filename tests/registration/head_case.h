#pragma once
// Shared by the ICP and combined-registration tests: the synthetic head (about 200k triangles)
// and its closest-point tree, built once per test program; and the errors of an estimated
// PointsToSurface against the truth.

#include "core/rigid_transform.h"
#include "registration/closest_point.h"
#include "registration/triangle_mesh.h"
#include "tests/support/test_surfaces.h"

#include <Eigen/Core>

#include <cmath>
#include <vector>

namespace ostnav::registration::testing {

struct HeadCase {
  TriangleMesh mesh = MakeHeadSurface(200000);
  ClosestPointTree tree{mesh};
  Eigen::Vector3d centroid = SurfaceCentroid(mesh);
};

inline const HeadCase& Head() {
  static const HeadCase head;
  return head;
}

// Where the collected points are measured: an arbitrary patient-reference pose, so that nothing
// depends on starting at the identity.
inline Rigid3 TruePointsToSurface() {
  return FromRotationVector(Eigen::Vector3d(0.3, -0.5, 0.2), Eigen::Vector3d(40, -25, 15))
      .inverse();
}

struct PoseErrors {
  double rotation_deg = 0;
  double centroid_mm = 0;    // displacement of the surface centroid
  double points_rms_mm = 0;  // RMS displacement of the given points (their true positions)
};

inline PoseErrors ErrorsOf(const Rigid3& estimate, const Rigid3& truth,
                           const std::vector<Eigen::Vector3d>& points_in_points_frame,
                           const Eigen::Vector3d& centroid_in_surface_frame) {
  PoseErrors errors;
  errors.rotation_deg = DegreesFromRadians(RotationAngleBetween(estimate.linear(), truth.linear()));
  const Eigen::Vector3d centroid_in_points_frame = truth.inverse() * centroid_in_surface_frame;
  errors.centroid_mm = (estimate * centroid_in_points_frame - centroid_in_surface_frame).norm();
  double sum = 0;
  for (const Eigen::Vector3d& p : points_in_points_frame) {
    sum += (estimate * p - truth * p).squaredNorm();
  }
  errors.points_rms_mm = std::sqrt(sum / static_cast<double>(points_in_points_frame.size()));
  return errors;
}

}  // namespace ostnav::registration::testing
