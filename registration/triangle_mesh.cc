#include "registration/triangle_mesh.h"

#include <Eigen/Geometry>

#include <vtkAlgorithm.h>
#include <vtkCallbackCommand.h>
#include <vtkCellArray.h>
#include <vtkCommand.h>
#include <vtkExecutive.h>
#include <vtkIdList.h>
#include <vtkNew.h>
#include <vtkOBJReader.h>
#include <vtkOBJWriter.h>
#include <vtkPLYReader.h>
#include <vtkPLYWriter.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataReader.h>
#include <vtkPolyDataWriter.h>
#include <vtkSTLReader.h>
#include <vtkSTLWriter.h>
#include <vtkSmartPointer.h>
#include <vtkTriangleFilter.h>
#include <vtkXMLPolyDataReader.h>
#include <vtkXMLPolyDataWriter.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <string>
#include <system_error>

namespace ostnav::registration {
namespace {

namespace fs = std::filesystem;

std::string LowerExtension(const fs::path& path) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return extension;
}

[[noreturn]] void Fail(const fs::path& path, const std::string& reason) {
  throw MeshFileError("mesh file " + path.string() + ": " + reason);
}

// Collects VTK's error and warning messages for one reader or writer (and its executive) instead
// of letting them go to VTK's global output window, so that they end up in our exception.
class VtkMessages {
 public:
  VtkMessages() {
    callback_->SetCallback(&VtkMessages::Collect);
    callback_->SetClientData(&text_);
  }
  VtkMessages(const VtkMessages&) = delete;
  VtkMessages& operator=(const VtkMessages&) = delete;

  void Watch(vtkAlgorithm* algorithm) {
    Observe(algorithm);
    Observe(algorithm->GetExecutive());
  }
  const std::string& text() const { return text_; }

 private:
  void Observe(vtkObject* object) {
    object->AddObserver(vtkCommand::ErrorEvent, callback_);
    object->AddObserver(vtkCommand::WarningEvent, callback_);
  }
  // VTK's messages read "ERROR: In <source>, line <n>\n<class> (<address>): <text>\n\n"; keep
  // <text>. The pipeline's "returned failure for request" (with its information dump) only
  // repeats that the reader failed: kept only if the reader itself said nothing.
  static void Collect(vtkObject*, unsigned long, void* client_data, void* call_data) {
    auto* text = static_cast<std::string*>(client_data);
    std::string message = call_data ? static_cast<const char*>(call_data) : "";
    if (message.find("returned failure for request") != std::string::npos) {
      if (text->empty()) *text = "the VTK reader failed";
      return;
    }
    if (const size_t header_end = message.find('\n');
        message.rfind("ERROR: In", 0) == 0 || message.rfind("Warning: In", 0) == 0) {
      message = header_end == std::string::npos ? "" : message.substr(header_end + 1);
    }
    if (const size_t object_end = message.find("): "); object_end != std::string::npos) {
      message = message.substr(object_end + 3);
    }
    message = message.substr(0, message.find('\n'));
    if (message.empty()) message = "(no message)";
    if (!text->empty()) *text += "; ";
    *text += message;
  }

  std::string text_;
  vtkNew<vtkCallbackCommand> callback_;
};

vtkSmartPointer<vtkAlgorithm> MakeReader(const fs::path& path, const std::string& extension) {
  const std::string name = path.string();
  if (extension == ".stl") {
    auto reader = vtkSmartPointer<vtkSTLReader>::New();
    reader->SetFileName(name.c_str());
    return reader;
  }
  if (extension == ".obj") {
    auto reader = vtkSmartPointer<vtkOBJReader>::New();
    reader->SetFileName(name.c_str());
    return reader;
  }
  if (extension == ".ply") {
    auto reader = vtkSmartPointer<vtkPLYReader>::New();
    reader->SetFileName(name.c_str());
    return reader;
  }
  if (extension == ".vtp") {
    auto reader = vtkSmartPointer<vtkXMLPolyDataReader>::New();
    reader->SetFileName(name.c_str());
    return reader;
  }
  if (extension == ".vtk") {
    auto reader = vtkSmartPointer<vtkPolyDataReader>::New();
    reader->SetFileName(name.c_str());
    return reader;
  }
  Fail(path, "unknown extension '" + extension + "' (expected .stl, .obj, .ply, .vtp or .vtk)");
}

TriangleMesh FromPolyData(vtkPolyData* triangles_only, const fs::path& path) {
  TriangleMesh mesh;
  vtkPoints* points = triangles_only->GetPoints();
  const vtkIdType n_points = points ? points->GetNumberOfPoints() : 0;
  mesh.vertices.resize(static_cast<size_t>(n_points));
  for (vtkIdType i = 0; i < n_points; ++i) {
    double xyz[3];
    points->GetPoint(i, xyz);
    if (!std::isfinite(xyz[0]) || !std::isfinite(xyz[1]) || !std::isfinite(xyz[2])) {
      Fail(path, "vertex " + std::to_string(i) + " has a non-finite coordinate");
    }
    mesh.vertices[static_cast<size_t>(i)] = Eigen::Vector3d(xyz[0], xyz[1], xyz[2]);
  }
  vtkCellArray* polys = triangles_only->GetPolys();
  mesh.triangles.reserve(static_cast<size_t>(polys->GetNumberOfCells()));
  vtkNew<vtkIdList> ids;
  for (polys->InitTraversal(); polys->GetNextCell(ids);) {
    if (ids->GetNumberOfIds() != 3) continue;  // vtkTriangleFilter emits triangles only
    mesh.triangles.push_back({static_cast<int>(ids->GetId(0)), static_cast<int>(ids->GetId(1)),
                              static_cast<int>(ids->GetId(2))});
  }
  return mesh;
}

vtkSmartPointer<vtkPolyData> ToPolyData(const TriangleMesh& mesh) {
  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  points->SetNumberOfPoints(static_cast<vtkIdType>(mesh.vertices.size()));
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    points->SetPoint(static_cast<vtkIdType>(i), mesh.vertices[i].data());
  }
  vtkNew<vtkCellArray> polys;
  for (const auto& t : mesh.triangles) {
    const vtkIdType ids[3] = {t[0], t[1], t[2]};
    polys->InsertNextCell(3, ids);
  }
  auto poly_data = vtkSmartPointer<vtkPolyData>::New();
  poly_data->SetPoints(points);
  poly_data->SetPolys(polys);
  return poly_data;
}

}  // namespace

TriangleMesh LoadTriangleMesh(const fs::path& path) {
  std::error_code error;
  if (!fs::exists(path, error)) Fail(path, "does not exist");
  if (!fs::is_regular_file(path, error)) Fail(path, "is not a regular file");
  if (fs::file_size(path, error) == 0) Fail(path, "is empty");
  if (!std::ifstream(path, std::ios::binary)) Fail(path, "cannot be opened for reading");
  const std::string extension = LowerExtension(path);

  VtkMessages messages;  // outlives the reader and the filter that report to it
  vtkSmartPointer<vtkAlgorithm> reader = MakeReader(path, extension);
  messages.Watch(reader);
  vtkNew<vtkTriangleFilter> triangulate;  // polygons and strips -> triangles; drops lines/points
  triangulate->PassLinesOff();
  triangulate->PassVertsOff();
  triangulate->SetInputConnection(reader->GetOutputPort());
  messages.Watch(triangulate);
  triangulate->Update();
  if (!messages.text().empty()) Fail(path, "cannot be read: " + messages.text());

  TriangleMesh mesh = FromPolyData(triangulate->GetOutput(), path);
  if (mesh.triangles.empty()) {
    Fail(path, mesh.vertices.empty() ? "contains no mesh (no points, no triangles)"
                                     : "contains no triangles (only points or lines)");
  }
  if (const std::string problem = MeshProblem(mesh); !problem.empty()) Fail(path, problem);
  return mesh;
}

void SaveTriangleMesh(const TriangleMesh& mesh, const fs::path& path) {
  if (const std::string problem = MeshProblem(mesh); !problem.empty()) {
    Fail(path, "refusing to write an invalid mesh: " + problem);
  }
  const std::string extension = LowerExtension(path);
  const std::string name = path.string();
  vtkSmartPointer<vtkPolyData> poly_data = ToPolyData(mesh);

  VtkMessages messages;  // outlives the writer that reports to it
  vtkSmartPointer<vtkAlgorithm> writer;
  if (extension == ".stl") {
    auto stl = vtkSmartPointer<vtkSTLWriter>::New();
    stl->SetFileName(name.c_str());
    stl->SetFileTypeToBinary();
    writer = stl;
  } else if (extension == ".obj") {
    auto obj = vtkSmartPointer<vtkOBJWriter>::New();
    obj->SetFileName(name.c_str());
    writer = obj;
  } else if (extension == ".ply") {
    auto ply = vtkSmartPointer<vtkPLYWriter>::New();
    ply->SetFileName(name.c_str());
    ply->SetFileTypeToBinary();
    writer = ply;
  } else if (extension == ".vtp") {
    auto vtp = vtkSmartPointer<vtkXMLPolyDataWriter>::New();
    vtp->SetFileName(name.c_str());
    writer = vtp;
  } else if (extension == ".vtk") {
    auto legacy = vtkSmartPointer<vtkPolyDataWriter>::New();
    legacy->SetFileName(name.c_str());
    writer = legacy;
  } else {
    Fail(path, "unknown extension '" + extension + "' (expected .stl, .obj, .ply, .vtp or .vtk)");
  }
  messages.Watch(writer);
  writer->SetInputDataObject(poly_data);
  writer->Update();
  if (!messages.text().empty()) Fail(path, "cannot be written: " + messages.text());
  std::error_code error;
  if (!fs::exists(path, error)) Fail(path, "cannot be written (no file was created)");
}

std::string MeshProblem(const TriangleMesh& mesh) {
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    if (!mesh.vertices[i].allFinite()) {
      return "vertex " + std::to_string(i) + " has a non-finite coordinate";
    }
  }
  const int n = static_cast<int>(mesh.vertices.size());
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& [a, b, c] = mesh.triangles[t];
    for (int index : {a, b, c}) {
      if (index < 0 || index >= n) {
        return "triangle " + std::to_string(t) + " refers to vertex " + std::to_string(index) +
               " of " + std::to_string(n);
      }
    }
    if (a == b || b == c || a == c) {
      return "triangle " + std::to_string(t) + " repeats a vertex";
    }
  }
  return "";
}

double TriangleArea(const TriangleMesh& mesh, int t) {
  const auto& [a, b, c] = mesh.triangles[static_cast<size_t>(t)];
  const Eigen::Vector3d& va = mesh.vertices[static_cast<size_t>(a)];
  return 0.5 * (mesh.vertices[static_cast<size_t>(b)] - va)
                   .cross(mesh.vertices[static_cast<size_t>(c)] - va)
                   .norm();
}

double SurfaceArea(const TriangleMesh& mesh) {
  double area = 0;
  for (int t = 0; t < static_cast<int>(mesh.triangles.size()); ++t) area += TriangleArea(mesh, t);
  return area;
}

Eigen::Vector3d SurfaceCentroid(const TriangleMesh& mesh) {
  Eigen::Vector3d weighted_sum = Eigen::Vector3d::Zero();
  double area = 0;
  for (int t = 0; t < static_cast<int>(mesh.triangles.size()); ++t) {
    const auto& [a, b, c] = mesh.triangles[static_cast<size_t>(t)];
    const double area_t = TriangleArea(mesh, t);
    weighted_sum += area_t *
                    (mesh.vertices[static_cast<size_t>(a)] + mesh.vertices[static_cast<size_t>(b)] +
                     mesh.vertices[static_cast<size_t>(c)]) /
                    3.0;
    area += area_t;
  }
  return area > 0 ? Eigen::Vector3d(weighted_sum / area) : Eigen::Vector3d::Zero();
}

}  // namespace ostnav::registration
