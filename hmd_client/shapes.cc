#include "hmd_client/shapes.h"

#include <vtkCubeSource.h>
#include <vtkLineSource.h>
#include <vtkNew.h>
#include <vtkPolyData.h>
#include <vtkSphereSource.h>
#include <vtkTriangleFilter.h>
#include <vtkTubeFilter.h>

#include <stdexcept>

namespace ostnav::hmd {
namespace {

// Triangulates a source's output and copies it into our mesh type.
registration::TriangleMesh FromVtk(vtkAlgorithm* source) {
  vtkNew<vtkTriangleFilter> triangles;
  triangles->SetInputConnection(source->GetOutputPort());
  triangles->PassLinesOff();
  triangles->PassVertsOff();
  triangles->Update();
  vtkPolyData* data = triangles->GetOutput();
  registration::TriangleMesh mesh;
  mesh.vertices.reserve(static_cast<std::size_t>(data->GetNumberOfPoints()));
  for (vtkIdType i = 0; i < data->GetNumberOfPoints(); ++i) {
    double p[3];
    data->GetPoint(i, p);
    mesh.vertices.emplace_back(p[0], p[1], p[2]);
  }
  vtkCellArray* polys = data->GetPolys();
  const vtkIdType* ids = nullptr;
  vtkIdType count = 0;
  for (polys->InitTraversal(); polys->GetNextCell(count, ids);) {
    if (count == 3) {
      mesh.triangles.push_back(
          {static_cast<int>(ids[0]), static_cast<int>(ids[1]), static_cast<int>(ids[2])});
    }
  }
  return mesh;
}

}  // namespace

registration::TriangleMesh SphereMesh(const Eigen::Vector3d& center, double radius_mm,
                                      int resolution) {
  vtkNew<vtkSphereSource> sphere;
  sphere->SetCenter(center.x(), center.y(), center.z());
  sphere->SetRadius(radius_mm);
  sphere->SetThetaResolution(resolution);
  sphere->SetPhiResolution(std::max(3, resolution / 2));
  return FromVtk(sphere);
}

registration::TriangleMesh TubeMesh(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                    double radius_mm, int sides) {
  if ((b - a).norm() == 0 || !(radius_mm > 0)) {
    throw std::invalid_argument("tube: needs two different end points and a positive radius");
  }
  vtkNew<vtkLineSource> line;
  line->SetPoint1(a.x(), a.y(), a.z());
  line->SetPoint2(b.x(), b.y(), b.z());
  vtkNew<vtkTubeFilter> tube;
  tube->SetInputConnection(line->GetOutputPort());
  tube->SetRadius(radius_mm);
  tube->SetNumberOfSides(sides);
  tube->CappingOn();
  return FromVtk(tube);
}

registration::TriangleMesh BoxMesh(const Eigen::Vector3d& center, const Eigen::Vector3d& size_mm) {
  vtkNew<vtkCubeSource> cube;
  cube->SetCenter(center.x(), center.y(), center.z());
  cube->SetXLength(size_mm.x());
  cube->SetYLength(size_mm.y());
  cube->SetZLength(size_mm.z());
  return FromVtk(cube);
}

}  // namespace ostnav::hmd
