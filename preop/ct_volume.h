#pragma once
// A CT volume and a label map: voxels on a grid with its geometry in the patient's physical
// coordinates.
//
// ONE convention for the whole project: physical coordinates are LPS millimetres (x towards the
// patient's Left, y Posterior, z Superior), as DICOM, ITK and PLUS use them. Files in RAS (NIfTI)
// are converted when read. Surfaces, fiducials and plans made from a volume are in the same LPS
// frame, called the image frame ("Image" in transform names such as ImageToReference).
//
// Voxel (i, j, k) is stored at i + size.x * (j + size.y * k) (i fastest, as in DICOM rows and
// MetaImage). Its centre is at
//   p_lps = origin + direction * diag(spacing) * (i, j, k)ᵀ,
// so column a of `direction` is the unit direction of index axis a in LPS.

#include <Eigen/Geometry>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace ostnav::preop {

struct VolumeGeometry {
  Eigen::Vector3i size = Eigen::Vector3i::Zero();           // voxels along i, j, k
  Eigen::Vector3d spacing_mm = Eigen::Vector3d::Ones();     // between voxel centres along i, j, k
  Eigen::Vector3d origin_lps_mm = Eigen::Vector3d::Zero();  // centre of voxel (0, 0, 0)
  Eigen::Matrix3d direction = Eigen::Matrix3d::Identity();  // orthonormal, det ±1

  // Continuous voxel index (i, j, k) -> LPS mm, and back.
  Eigen::Affine3d IjkToLps() const;
  Eigen::Vector3d IndexToLps(const Eigen::Vector3d& ijk) const;
  Eigen::Vector3d LpsToIndex(const Eigen::Vector3d& lps_mm) const;

  std::size_t VoxelCount() const;
  std::size_t Offset(int i, int j, int k) const {
    return static_cast<std::size_t>(i) +
           static_cast<std::size_t>(size.x()) *
               (static_cast<std::size_t>(j) + static_cast<std::size_t>(size.y()) * k);
  }
  bool Contains(int i, int j, int k) const {
    return i >= 0 && j >= 0 && k >= 0 && i < size.x() && j < size.y() && k < size.z();
  }
  double VoxelVolumeMm3() const { return spacing_mm.prod(); }

  // Empty if usable; otherwise why not (an empty grid, a spacing that is not positive and
  // finite, a direction that is not orthonormal).
  std::string Problem() const;
};

// Hounsfield units, rescale slope and intercept already applied.
struct CtVolume {
  VolumeGeometry geometry;
  std::vector<float> hu;  // geometry.VoxelCount() values

  float At(int i, int j, int k) const { return hu[geometry.Offset(i, j, k)]; }
};

// 0 is background; 1..255 are labels (bone, soft tissue, ...), on the geometry of a CT.
struct LabelMap {
  VolumeGeometry geometry;
  std::vector<std::uint8_t> labels;  // geometry.VoxelCount() values

  std::size_t Count(std::uint8_t label) const;
};

}  // namespace ostnav::preop
