#pragma once
// A triangle mesh in millimetres (a skin or bone surface from the pre-operative image, a tool or
// phantom model), and loading / saving it through VTK's readers and writers.
//
// Formats, chosen by the file extension (case-insensitive): .stl, .obj, .ply, .vtp (VTK XML
// poly data) and .vtk (VTK legacy poly data). Polygons are triangulated (vtkTriangleFilter);
// lines and vertices in the file are not surface and are ignored. The vertex coordinates are kept
// as they are in the file: the mesh is in the frame of the file (usually the image frame).

#include <Eigen/Core>

#include <array>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace ostnav::registration {

struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;      // mm
  std::vector<std::array<int, 3>> triangles;  // indices into `vertices`
};

// A mesh file that cannot be used: missing, unreadable, empty, not a mesh, without triangles,
// with non-finite coordinates. The message names the file and the reason.
class MeshFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Reads a mesh file. Throws MeshFileError naming the file for a missing, unreadable, empty or
// unparsable file, an unknown extension, a file without triangles (only lines or points), or
// non-finite coordinates.
TriangleMesh LoadTriangleMesh(const std::filesystem::path& path);

// Writes `mesh` with the VTK writer for the extension (binary STL / PLY, ASCII OBJ, VTP, legacy
// VTK). Throws MeshFileError naming the file if it cannot be written or the extension is unknown.
void SaveTriangleMesh(const TriangleMesh& mesh, const std::filesystem::path& path);

// Empty string if every triangle refers to existing, pairwise different vertices and every
// coordinate is finite; otherwise the first problem found, naming the triangle or vertex.
std::string MeshProblem(const TriangleMesh& mesh);

// Area of triangle `t` (mm^2) and the total surface area.
double TriangleArea(const TriangleMesh& mesh, int t);
double SurfaceArea(const TriangleMesh& mesh);

// Area-weighted centroid of the surface (mm): the point registration errors are often quoted at.
Eigen::Vector3d SurfaceCentroid(const TriangleMesh& mesh);

}  // namespace ostnav::registration
