#pragma once
// Segmenting a CT into label maps: threshold, region growing from seeds, connected components,
// hole filling, and the manual corrections of a semi-automatic segmentation (adding and removing
// regions). Label maps share the CT's geometry (LPS, see ct_volume.h); label 0 is background.
//
// Connectivity is 6 (face neighbours) throughout: a segmentation does not leak through a
// voxel's edge or corner. The flood fill is a queue over our own arrays: VTK's
// vtkImageConnectivityFilter would need the volume copied into and out of vtkImageData and
// caps the number of components at its label type.

#include "core/refused_input.h"
#include "preop/ct_volume.h"

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace ostnav::preop {

// Connected components of the non-zero voxels of `mask` (one value per voxel of `geometry`).
struct Components {
  std::vector<int> component;      // per voxel: 0 background, else 1..sizes.size()
  std::vector<std::size_t> sizes;  // voxels of component c at sizes[c - 1], largest first
};
Components LabelComponents(const VolumeGeometry& geometry, const std::vector<std::uint8_t>& mask);

// Every voxel with lower_hu <= HU <= upper_hu becomes `label`, the rest 0.
LabelMap Threshold(const CtVolume& ct, float lower_hu, float upper_hu, std::uint8_t label = 1);

// The voxels within [lower_hu, upper_hu] connected to at least one seed (LPS mm) become `label`.
// Throws RefusedInput for a seed outside the volume or whose voxel is outside the window (it
// names the seed and its HU).
LabelMap RegionGrow(const CtVolume& ct, const std::vector<Eigen::Vector3d>& seeds_lps_mm,
                    float lower_hu, float upper_hu, std::uint8_t label = 1);

// Keeps only the largest connected component of `label` (other voxels of it become 0).
void KeepLargestComponent(LabelMap& labels, std::uint8_t label);
// Removes the components of `label` smaller than `min_voxels`. Returns how many were removed.
std::size_t RemoveSmallComponents(LabelMap& labels, std::uint8_t label, std::size_t min_voxels);

// Fills the cavities of `label`: background voxels not connected to the border of the volume
// through background become `label`. Returns the number of voxels filled.
std::size_t FillHoles(LabelMap& labels, std::uint8_t label);

// Manual corrections. A sphere paints (or erases) every voxel whose centre is within radius_mm
// of centre_lps_mm; Remove* erase only voxels of `label`.
void AddSphere(LabelMap& labels, const Eigen::Vector3d& centre_lps_mm, double radius_mm,
               std::uint8_t label);
void RemoveSphere(LabelMap& labels, const Eigen::Vector3d& centre_lps_mm, double radius_mm,
                  std::uint8_t label);
// Every non-zero voxel of `region` (same geometry, else std::invalid_argument) becomes `label`,
// or, for RemoveRegion, a voxel of `label` becomes 0.
void AddRegion(LabelMap& labels, const LabelMap& region, std::uint8_t label);
void RemoveRegion(LabelMap& labels, const LabelMap& region, std::uint8_t label);

}  // namespace ostnav::preop
