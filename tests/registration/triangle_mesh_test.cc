// Mesh files through VTK: every format written and read back, polygons triangulated, and a clear
// error naming the file for anything that is not a triangle mesh.
#include "registration/triangle_mesh.h"

#include "tests/support/test_surfaces.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

namespace ostnav::registration {
namespace {
namespace fs = std::filesystem;

class TriangleMeshTest : public ::testing::Test {
 protected:
  void SetUp() override {
    folder_ = fs::temp_directory_path() /
              ("ostnav_mesh_" +
               std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(folder_);
    fs::create_directories(folder_);
  }
  void TearDown() override { fs::remove_all(folder_); }

  fs::path Write(const std::string& name, const std::string& content) {
    const fs::path path = folder_ / name;
    std::ofstream(path, std::ios::binary) << content;
    return path;
  }
  // The error message for loading `path`, or "" if it loaded.
  static std::string LoadError(const fs::path& path) {
    try {
      LoadTriangleMesh(path);
    } catch (const MeshFileError& e) {
      return e.what();
    }
    return "";
  }
  fs::path folder_;
};

// Sorted triangle centroids: the geometry, independent of vertex numbering and merging.
std::vector<Eigen::Vector3d> Centroids(const TriangleMesh& mesh) {
  std::vector<Eigen::Vector3d> centroids;
  for (const auto& [a, b, c] : mesh.triangles) {
    centroids.push_back((mesh.vertices[static_cast<size_t>(a)] +
                         mesh.vertices[static_cast<size_t>(b)] +
                         mesh.vertices[static_cast<size_t>(c)]) /
                        3.0);
  }
  std::sort(centroids.begin(), centroids.end(), [](const auto& p, const auto& q) {
    return std::lexicographical_compare(p.data(), p.data() + 3, q.data(), q.data() + 3);
  });
  return centroids;
}

TEST_F(TriangleMeshTest, EveryFormatRoundTrips) {
  // A cylinder of 2 x 24 x 3 triangles with coordinates that are not round numbers.
  TriangleMesh mesh = MakeCylinder(12.345, 30.5, 24, 3);
  for (Eigen::Vector3d& v : mesh.vertices) v += Eigen::Vector3d(100.25, -50.5, 1234.125);
  const std::vector<Eigen::Vector3d> expected = Centroids(mesh);
  // STL stores 32-bit floats: about 1e-4 mm at 1234 mm. The others keep doubles or print them
  // with enough digits for 1e-6.
  for (const auto& [extension, tolerance] :
       std::vector<std::pair<std::string, double>>{{".stl", 2e-4},
                                                   {".ply", 2e-4},
                                                   {".vtp", 1e-6},
                                                   {".vtk", 1e-6},
                                                   {".obj", 1e-4},
                                                   {".STL", 2e-4}}) {
    SCOPED_TRACE(extension);
    const fs::path path = folder_ / ("model" + extension);
    SaveTriangleMesh(mesh, path);
    const TriangleMesh read = LoadTriangleMesh(path);
    ASSERT_EQ(read.triangles.size(), mesh.triangles.size());
    EXPECT_TRUE(MeshProblem(read).empty()) << MeshProblem(read);
    EXPECT_NEAR(SurfaceArea(read), SurfaceArea(mesh), 1e-3);
    const std::vector<Eigen::Vector3d> centroids = Centroids(read);
    double worst = 0;
    for (size_t i = 0; i < centroids.size(); ++i)
      worst = std::max(worst, (centroids[i] - expected[i]).norm());
    EXPECT_LT(worst, tolerance);
  }
}

TEST_F(TriangleMeshTest, PolygonsAreTriangulatedAndLinesIgnored) {
  const fs::path path = Write("quad_and_line.vtk",
                              "# vtk DataFile Version 3.0\nquad\nASCII\nDATASET POLYDATA\n"
                              "POINTS 5 double\n0 0 0  2 0 0  2 3 0  0 3 0  9 9 9\n"
                              "POLYGONS 1 5\n4 0 1 2 3\nLINES 1 3\n2 3 4\n");
  const TriangleMesh mesh = LoadTriangleMesh(path);
  EXPECT_EQ(mesh.triangles.size(), 2u);
  EXPECT_NEAR(SurfaceArea(mesh), 6.0, 1e-12);
}

TEST_F(TriangleMeshTest, MissingEmptyGarbageAndNonTriangleFilesAreErrorsNamingTheFile) {
  const fs::path missing = folder_ / "missing.stl";
  EXPECT_NE(LoadError(missing).find(missing.string()), std::string::npos);
  EXPECT_NE(LoadError(missing).find("does not exist"), std::string::npos) << LoadError(missing);

  const fs::path empty = Write("empty.stl", "");
  EXPECT_NE(LoadError(empty).find(empty.string() + ": is empty"), std::string::npos)
      << LoadError(empty);

  for (const char* extension : {".stl", ".obj", ".ply", ".vtp", ".vtk"}) {
    SCOPED_TRACE(extension);
    const fs::path garbage =
        Write(std::string("garbage") + extension, "this is not a mesh\njust some text, 1 2 3\n");
    const std::string error = LoadError(garbage);
    EXPECT_NE(error.find(garbage.string()), std::string::npos) << error;
    std::cout << error << "\n";
  }

  const fs::path lines = Write("lines.vtk",
                               "# vtk DataFile Version 3.0\nlines\nASCII\nDATASET POLYDATA\n"
                               "POINTS 3 double\n0 0 0 1 0 0 1 1 0\nLINES 1 4\n3 0 1 2\n");
  EXPECT_NE(LoadError(lines).find("no triangles"), std::string::npos) << LoadError(lines);

  const fs::path unknown = Write("model.xyz", "1 2 3\n");
  EXPECT_NE(LoadError(unknown).find("unknown extension '.xyz'"), std::string::npos)
      << LoadError(unknown);

  EXPECT_NE(LoadError(folder_).find("not a regular file"), std::string::npos) << LoadError(folder_);
}

TEST_F(TriangleMeshTest, WritingToAMissingFolderIsAnErrorNamingTheFile) {
  const fs::path path = folder_ / "no_such_folder" / "model.stl";
  try {
    SaveTriangleMesh(MakeFlatSquare(10, 2), path);
    ADD_FAILURE() << "writing into a missing folder succeeded";
  } catch (const MeshFileError& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
}

TEST(MeshProblemTest, NamesTheFirstProblem) {
  TriangleMesh mesh = MakeFlatSquare(10, 2);
  EXPECT_EQ(MeshProblem(mesh), "");
  mesh.triangles[5] = {1, 1, 2};
  EXPECT_EQ(MeshProblem(mesh), "triangle 5 repeats a vertex");
  mesh.vertices[4].x() = std::nan("");
  EXPECT_EQ(MeshProblem(mesh), "vertex 4 has a non-finite coordinate");
}

}  // namespace
}  // namespace ostnav::registration
