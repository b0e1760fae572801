#include "preop/ct_volume.h"

#include "core/rigid_transform.h"

#include <algorithm>
#include <cmath>

namespace ostnav::preop {

Eigen::Affine3d VolumeGeometry::IjkToLps() const {
  Eigen::Affine3d ijk_to_lps = Eigen::Affine3d::Identity();
  ijk_to_lps.linear() = direction * spacing_mm.asDiagonal();
  ijk_to_lps.translation() = origin_lps_mm;
  return ijk_to_lps;
}

Eigen::Vector3d VolumeGeometry::IndexToLps(const Eigen::Vector3d& ijk) const {
  return origin_lps_mm + direction * spacing_mm.cwiseProduct(ijk);
}

Eigen::Vector3d VolumeGeometry::LpsToIndex(const Eigen::Vector3d& lps_mm) const {
  // direction is orthonormal: its inverse is its transpose.
  return (direction.transpose() * (lps_mm - origin_lps_mm)).cwiseQuotient(spacing_mm);
}

std::size_t VolumeGeometry::VoxelCount() const {
  if ((size.array() <= 0).any()) return 0;
  return static_cast<std::size_t>(size.x()) * static_cast<std::size_t>(size.y()) *
         static_cast<std::size_t>(size.z());
}

std::string VolumeGeometry::Problem() const {
  if ((size.array() <= 0).any()) {
    return "the grid is empty (" + std::to_string(size.x()) + " x " + std::to_string(size.y()) +
           " x " + std::to_string(size.z()) + " voxels)";
  }
  for (int a = 0; a < 3; ++a) {
    if (!std::isfinite(spacing_mm[a]) || spacing_mm[a] <= 0) {
      return "voxel spacing " + FormatShortest(spacing_mm[a]) + " mm along axis " +
             std::to_string(a) + " is not a positive number";
    }
  }
  if (!origin_lps_mm.allFinite()) return "the origin is not finite";
  const Eigen::Matrix3d proper =
      direction.determinant() < 0
          ? Eigen::Matrix3d(direction * Eigen::Vector3d(1, 1, -1).asDiagonal())
          : direction;
  const std::string rotation = RotationProblem(proper);
  if (!rotation.empty()) return "the direction matrix is not orthonormal: " + rotation;
  return "";
}

std::size_t LabelMap::Count(std::uint8_t label) const {
  return static_cast<std::size_t>(std::count(labels.begin(), labels.end(), label));
}

}  // namespace ostnav::preop
