#pragma once
// Surface models from label maps or directly from a CT: iso-surface (VTK's flying edges),
// decimation to a target triangle count (quadric), smoothing that does not shrink the model
// (windowed sinc), consistent outward normals; and the measures of a surface.
//
// Surfaces are in the volume's physical LPS millimetres (ct_volume.h): VTK runs on the voxel
// grid scaled by the spacing, then the direction and origin are applied to every vertex (VTK
// 9.1's filters ignore an image's direction). Triangles are wound so that their normals (right
// hand) point out of the model, as STL and the ICP expect.

#include "preop/ct_volume.h"
#include "registration/triangle_mesh.h"

#include <cstdint>
#include <optional>

namespace ostnav::preop {

struct SurfaceOptions {
  // Gaussian blur of a binary label map before its iso-surface at 0.5, in mm (0: none). It takes
  // the voxel staircase away; it moves a surface of curvature radius R inwards by about
  // sigma^2 / R.
  double label_blur_sigma_mm = 0.0;
  // Windowed-sinc smoothing: iterations (0: none) and pass band (0..2; lower is smoother).
  int smoothing_iterations = 20;
  double smoothing_pass_band = 0.1;
  // Decimation: keep this fraction of the triangles (1: none), or a target count if set.
  double keep_fraction = 1.0;
  std::optional<int> target_triangles;
  // Keep only the largest connected piece of surface (drops specks from noise).
  bool largest_piece_only = true;
};

// The surface of the voxels of `label`.
registration::TriangleMesh SurfaceFromLabels(const LabelMap& labels, std::uint8_t label,
                                             const SurfaceOptions& options = {});
// The iso-surface of the CT at `iso_hu` (partial-volume voxels place it between voxels).
registration::TriangleMesh IsoSurface(const CtVolume& ct, float iso_hu,
                                      const SurfaceOptions& options = {});

// The steps on their own (each returns a new mesh; the input is unchanged).
registration::TriangleMesh Decimate(const registration::TriangleMesh& mesh, int target_triangles);
registration::TriangleMesh SmoothSurface(const registration::TriangleMesh& mesh, int iterations,
                                         double pass_band);
registration::TriangleMesh LargestPiece(const registration::TriangleMesh& mesh);
// Consistent winding, outwards for a closed surface (vtkPolyDataNormals).
registration::TriangleMesh OrientOutward(const registration::TriangleMesh& mesh);

struct SurfaceMeasures {
  std::size_t vertices = 0;
  std::size_t triangles = 0;
  double area_mm2 = 0;
  double volume_mm3 = 0;           // enclosed volume (divergence theorem); meaningful when closed
  std::size_t boundary_edges = 0;  // edges of one triangle only
  std::size_t non_manifold_edges = 0;  // edges of three or more triangles
  bool closed() const { return boundary_edges == 0 && non_manifold_edges == 0; }
};
SurfaceMeasures MeasureSurface(const registration::TriangleMesh& mesh);

// The symmetric Hausdorff distance (mm): the largest distance from a vertex of either mesh to
// the other surface (point to triangle, vtkHausdorffDistancePointSetFilter).
double HausdorffDistance(const registration::TriangleMesh& a, const registration::TriangleMesh& b);

}  // namespace ostnav::preop
