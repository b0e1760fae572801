#pragma once
// A procedural pelvis-like CT with titanium-like fiducial screws at known positions, so the
// pre-operative pipeline (segmentation, surfaces, fiducials, registration) runs end to end
// without patient data, against ground truth.
//
// Anatomy in LPS mm around (0, 0, 0): air (-1000 HU) around an elliptic body of soft tissue
// (40 HU) holding a bladder (10 HU), and bone (700 HU): two iliac wings (thick tilted ellipsoids),
// a sacrum and a pubic ring. Each voxel takes the mean of 2 x 2 x 2 samples (partial volume), and
// 6 x 6 x 6 near the screws. Screws are titanium cylinders (3000 HU), 2.4 mm x 6 mm, wholly
// inside the iliac wings along the wings' thin axis; their ground-truth position is the centre
// of the cylinder, which is the centroid of its titanium. Gaussian noise (Box-Muller over
// std::mt19937, whose output the standard fixes) makes the volume identical for a seed on every
// platform; HU are rounded to integers as a scanner stores them.

#include "preop/ct_volume.h"

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace ostnav::preop {

struct PhantomScrew {
  int id = 0;
  Eigen::Vector3d centre_lps_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitY();  // unit
  double diameter_mm = 2.4;
  double length_mm = 6.0;
};

struct PhantomOptions {
  std::uint32_t seed = 8;
  int screw_count = 7;  // 1 to 8
  double noise_hu = 15.0;
  Eigen::Vector3i size{160, 128, 84};
  Eigen::Vector3d spacing_mm{1.25, 1.25, 1.5};
};

struct Phantom {
  CtVolume ct;
  std::vector<PhantomScrew> screws;
  PhantomOptions options;
};

inline constexpr float kPhantomAirHu = -1000.f;
inline constexpr float kPhantomSoftTissueHu = 40.f;
inline constexpr float kPhantomBladderHu = 10.f;
inline constexpr float kPhantomBoneHu = 700.f;
inline constexpr float kPhantomTitaniumHu = 3000.f;

Phantom MakePelvisPhantom(const PhantomOptions& options = {});

// The ground truth as JSON: the options, the geometry, the materials and every screw.
std::string PhantomTruthJson(const Phantom& phantom);

}  // namespace ostnav::preop
