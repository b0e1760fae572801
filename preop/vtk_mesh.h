#pragma once
// Internal to preop/: TriangleMesh <-> vtkPolyData, for running VTK filters on our meshes.

#include "registration/triangle_mesh.h"

#include <vtkCellArray.h>
#include <vtkIdList.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>
#include <vtkTriangleFilter.h>

namespace ostnav::preop {

inline vtkSmartPointer<vtkPolyData> ToPolyData(const registration::TriangleMesh& mesh) {
  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  points->SetNumberOfPoints(static_cast<vtkIdType>(mesh.vertices.size()));
  for (std::size_t n = 0; n < mesh.vertices.size(); ++n) {
    points->SetPoint(static_cast<vtkIdType>(n), mesh.vertices[n].data());
  }
  vtkNew<vtkCellArray> polys;
  for (const auto& t : mesh.triangles) {
    const vtkIdType ids[3] = {t[0], t[1], t[2]};
    polys->InsertNextCell(3, ids);
  }
  vtkSmartPointer<vtkPolyData> poly = vtkSmartPointer<vtkPolyData>::New();
  poly->SetPoints(points);
  poly->SetPolys(polys);
  return poly;
}

// The triangles of `poly` (polygons are triangulated; lines and vertices dropped). Points that no
// triangle uses are dropped too.
inline registration::TriangleMesh FromPolyData(vtkPolyData* poly) {
  vtkNew<vtkTriangleFilter> triangles;
  triangles->SetInputData(poly);
  triangles->PassLinesOff();
  triangles->PassVertsOff();
  triangles->Update();
  vtkPolyData* out = triangles->GetOutput();
  registration::TriangleMesh mesh;
  std::vector<int> new_index(static_cast<std::size_t>(out->GetNumberOfPoints()), -1);
  vtkCellArray* polys = out->GetPolys();
  vtkNew<vtkIdList> ids;
  polys->InitTraversal();
  while (polys->GetNextCell(ids)) {
    if (ids->GetNumberOfIds() != 3) continue;
    std::array<int, 3> triangle{};
    for (int c = 0; c < 3; ++c) {
      const vtkIdType id = ids->GetId(c);
      int& index = new_index[static_cast<std::size_t>(id)];
      if (index < 0) {
        double p[3];
        out->GetPoint(id, p);
        index = static_cast<int>(mesh.vertices.size());
        mesh.vertices.emplace_back(p[0], p[1], p[2]);
      }
      triangle[c] = index;
    }
    mesh.triangles.push_back(triangle);
  }
  return mesh;
}

}  // namespace ostnav::preop
