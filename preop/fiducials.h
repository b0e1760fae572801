#pragma once
// Finding fiducial markers in a CT: bright, dense markers (titanium mini-screws, steel beads)
// placed before the scan, used for the paired-point registration of image to patient.
//
// Voxels at or above the threshold form blobs (6-connected). Each blob is checked for size and
// shape, then located with sub-voxel precision: the intensity-weighted centroid of the voxels
// within two voxels of the blob, each weighted by its HU above the local background (the median
// of a shell around them), so the partial-volume voxels at the marker's edge count as much of
// the marker as they hold. Positions are in the CT's LPS frame (ct_volume.h).
//
// The search says when it cannot be trusted: fewer markers than required, or ambiguous ones
// (two accepted markers closer than min_separation_mm, or a rejected blob close to a size or
// shape limit, which may be a marker the limits wrongly dropped).

#include "preop/ct_volume.h"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace ostnav::preop {

struct FiducialOptions {
  float threshold_hu = 2000.f;    // above dense cortical bone
  double min_volume_mm3 = 2.0;    // of the voxels above threshold
  double max_volume_mm3 = 200.0;  // a 5 x 10 mm screw is about 200 mm^3
  double max_elongation = 6.0;    // longest / shortest principal extent (wires, plates are longer)
  int min_count = 3;              // a paired-point registration needs three
  double min_separation_mm = 5.0;
};

struct FiducialCandidate {
  Eigen::Vector3d position_lps_mm = Eigen::Vector3d::Zero();  // weighted centroid
  std::size_t voxels = 0;                                     // above threshold
  double volume_mm3 = 0;  // voxels above threshold times the voxel volume
  float peak_hu = 0;
  double elongation = 1;  // sqrt of the largest / smallest eigenvalue of the weighted spread
  std::string rejection;  // empty when accepted
};

struct FiducialSearch {
  std::vector<FiducialCandidate> fiducials;  // accepted, ordered by position (z, then y, x)
  std::vector<FiducialCandidate> rejected;   // with the reason
  // Empty when the result can be used; otherwise "too few ..." or "ambiguous ...".
  std::string problem;
};

FiducialSearch FindFiducials(const CtVolume& ct, const FiducialOptions& options = {});

}  // namespace ostnav::preop
