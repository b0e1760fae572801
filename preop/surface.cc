#include "preop/surface.h"

#include "preop/vtk_mesh.h"

#include <vtkFloatArray.h>
#include <vtkFlyingEdges3D.h>
#include <vtkHausdorffDistancePointSetFilter.h>
#include <vtkImageData.h>
#include <vtkImageGaussianSmooth.h>
#include <vtkPointData.h>
#include <vtkPolyDataConnectivityFilter.h>
#include <vtkPolyDataNormals.h>
#include <vtkQuadricDecimation.h>
#include <vtkWindowedSincPolyDataFilter.h>

#include <algorithm>
#include <map>
#include <stdexcept>
#include <utility>

namespace ostnav::preop {
namespace {

using registration::TriangleMesh;

// The grid scaled by its spacing, at the origin, axis aligned: VTK's frame for the filters.
vtkSmartPointer<vtkImageData> ScaledImage(const VolumeGeometry& g) {
  vtkSmartPointer<vtkImageData> image = vtkSmartPointer<vtkImageData>::New();
  image->SetDimensions(g.size.x(), g.size.y(), g.size.z());
  image->SetSpacing(g.spacing_mm.x(), g.spacing_mm.y(), g.spacing_mm.z());
  image->SetOrigin(0, 0, 0);
  return image;
}

void SetScalars(vtkImageData* image, const std::vector<float>& values) {
  vtkNew<vtkFloatArray> scalars;
  scalars->SetNumberOfTuples(static_cast<vtkIdType>(values.size()));
  std::copy(values.begin(), values.end(), scalars->GetPointer(0));
  image->GetPointData()->SetScalars(scalars);
}

// Scaled-grid mm -> LPS mm; a mirroring direction (det -1) also reverses the winding.
TriangleMesh ToLps(TriangleMesh mesh, const VolumeGeometry& g) {
  for (Eigen::Vector3d& v : mesh.vertices) v = g.origin_lps_mm + g.direction * v;
  if (g.direction.determinant() < 0) {
    for (auto& t : mesh.triangles) std::swap(t[1], t[2]);
  }
  return mesh;
}

TriangleMesh Contour(vtkImageData* image, double value) {
  vtkNew<vtkFlyingEdges3D> contour;
  contour->SetInputData(image);
  contour->SetValue(0, value);
  contour->ComputeNormalsOff();
  contour->ComputeGradientsOff();
  contour->ComputeScalarsOff();
  contour->Update();
  return FromPolyData(contour->GetOutput());
}

TriangleMesh Finish(TriangleMesh mesh, const SurfaceOptions& options) {
  if (mesh.triangles.empty()) return mesh;
  if (options.largest_piece_only) mesh = LargestPiece(mesh);
  if (options.smoothing_iterations > 0) {
    mesh = SmoothSurface(mesh, options.smoothing_iterations, options.smoothing_pass_band);
  }
  int target = static_cast<int>(mesh.triangles.size());
  if (options.target_triangles) {
    target = *options.target_triangles;
  } else if (options.keep_fraction < 1.0) {
    target = static_cast<int>(options.keep_fraction * static_cast<double>(mesh.triangles.size()));
  }
  if (target < static_cast<int>(mesh.triangles.size())) mesh = Decimate(mesh, target);
  return OrientOutward(mesh);
}

}  // namespace

TriangleMesh SurfaceFromLabels(const LabelMap& labels, std::uint8_t label,
                               const SurfaceOptions& options) {
  const VolumeGeometry& g = labels.geometry;
  std::vector<float> inside(labels.labels.size());
  for (std::size_t n = 0; n < inside.size(); ++n) inside[n] = labels.labels[n] == label ? 1.f : 0.f;
  vtkSmartPointer<vtkImageData> image = ScaledImage(g);
  SetScalars(image, inside);
  TriangleMesh mesh;
  if (options.label_blur_sigma_mm > 0) {
    vtkNew<vtkImageGaussianSmooth> blur;
    blur->SetInputData(image);
    blur->SetDimensionality(3);
    blur->SetStandardDeviations(options.label_blur_sigma_mm / g.spacing_mm.x(),
                                options.label_blur_sigma_mm / g.spacing_mm.y(),
                                options.label_blur_sigma_mm / g.spacing_mm.z());
    blur->SetRadiusFactors(3, 3, 3);
    blur->Update();
    mesh = Contour(blur->GetOutput(), 0.5);
  } else {
    mesh = Contour(image, 0.5);
  }
  return ToLps(Finish(std::move(mesh), options), g);
}

TriangleMesh IsoSurface(const CtVolume& ct, float iso_hu, const SurfaceOptions& options) {
  vtkSmartPointer<vtkImageData> image = ScaledImage(ct.geometry);
  SetScalars(image, ct.hu);
  return ToLps(Finish(Contour(image, iso_hu), options), ct.geometry);
}

TriangleMesh Decimate(const TriangleMesh& mesh, int target_triangles) {
  if (mesh.triangles.empty() || target_triangles >= static_cast<int>(mesh.triangles.size())) {
    return mesh;
  }
  if (target_triangles < 4) throw std::invalid_argument("a surface needs at least 4 triangles");
  vtkNew<vtkQuadricDecimation> decimate;
  decimate->SetInputData(ToPolyData(mesh));
  decimate->SetTargetReduction(1.0 - static_cast<double>(target_triangles) /
                                         static_cast<double>(mesh.triangles.size()));
  decimate->VolumePreservationOn();
  decimate->Update();
  return FromPolyData(decimate->GetOutput());
}

TriangleMesh SmoothSurface(const TriangleMesh& mesh, int iterations, double pass_band) {
  if (mesh.triangles.empty() || iterations <= 0) return mesh;
  vtkNew<vtkWindowedSincPolyDataFilter> smooth;
  smooth->SetInputData(ToPolyData(mesh));
  smooth->SetNumberOfIterations(iterations);
  smooth->SetPassBand(pass_band);
  smooth->BoundarySmoothingOff();
  smooth->FeatureEdgeSmoothingOff();
  smooth->NonManifoldSmoothingOn();
  smooth->NormalizeCoordinatesOn();  // the pass band then means the same at any model size
  smooth->Update();
  return FromPolyData(smooth->GetOutput());
}

TriangleMesh LargestPiece(const TriangleMesh& mesh) {
  if (mesh.triangles.empty()) return mesh;
  vtkNew<vtkPolyDataConnectivityFilter> connectivity;
  connectivity->SetInputData(ToPolyData(mesh));
  connectivity->SetExtractionModeToLargestRegion();
  connectivity->Update();
  return FromPolyData(connectivity->GetOutput());
}

TriangleMesh OrientOutward(const TriangleMesh& mesh) {
  if (mesh.triangles.empty()) return mesh;
  vtkNew<vtkPolyDataNormals> normals;
  normals->SetInputData(ToPolyData(mesh));
  normals->ConsistencyOn();
  normals->AutoOrientNormalsOn();
  normals->SplittingOff();
  normals->ComputeCellNormalsOff();
  normals->Update();
  TriangleMesh oriented = FromPolyData(normals->GetOutput());
  // AutoOrient works piece by piece on closed pieces; make sure the whole encloses positively.
  if (MeasureSurface(oriented).volume_mm3 < 0) {
    for (auto& t : oriented.triangles) std::swap(t[1], t[2]);
  }
  return oriented;
}

SurfaceMeasures MeasureSurface(const TriangleMesh& mesh) {
  SurfaceMeasures measures;
  measures.vertices = mesh.vertices.size();
  measures.triangles = mesh.triangles.size();
  measures.area_mm2 = registration::SurfaceArea(mesh);
  std::map<std::pair<int, int>, int> edge_use;
  double six_volume = 0;
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d& a = mesh.vertices[t[0]];
    const Eigen::Vector3d& b = mesh.vertices[t[1]];
    const Eigen::Vector3d& c = mesh.vertices[t[2]];
    six_volume += a.dot(b.cross(c));
    for (int e = 0; e < 3; ++e) {
      const int u = t[e], v = t[(e + 1) % 3];
      ++edge_use[{std::min(u, v), std::max(u, v)}];
    }
  }
  measures.volume_mm3 = six_volume / 6.0;
  for (const auto& [edge, uses] : edge_use) {
    if (uses == 1) ++measures.boundary_edges;
    if (uses > 2) ++measures.non_manifold_edges;
  }
  return measures;
}

double HausdorffDistance(const TriangleMesh& a, const TriangleMesh& b) {
  vtkNew<vtkHausdorffDistancePointSetFilter> hausdorff;
  hausdorff->SetInputData(0, ToPolyData(a));
  hausdorff->SetInputData(1, ToPolyData(b));
  hausdorff->SetTargetDistanceMethodToPointToCell();
  hausdorff->Update();
  return hausdorff->GetHausdorffDistance();
}

}  // namespace ostnav::preop
