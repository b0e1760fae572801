#pragma once
// Geometry on the GPU: a triangle mesh with per-vertex normals, or a set of line segments, in its
// own frame (millimetres). Needs a current context; not copyable (owns GL buffers).

#include "registration/triangle_mesh.h"

#include <Eigen/Core>

#include <utility>
#include <vector>

namespace ostnav::hmd {

class GpuMesh {
 public:
  // Uploads `mesh` with smooth normals (area-weighted vertex normals).
  static GpuMesh Triangles(const registration::TriangleMesh& mesh);
  // Uploads line segments (each a pair of end points), drawn as GL_LINES.
  static GpuMesh Lines(const std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>>& segments);

  GpuMesh(GpuMesh&& other) noexcept;
  GpuMesh& operator=(GpuMesh&& other) noexcept;
  GpuMesh(const GpuMesh&) = delete;
  GpuMesh& operator=(const GpuMesh&) = delete;
  ~GpuMesh();

  // Draws with the program in use (attribute 0: position, 1: normal).
  void Draw() const;
  int triangle_count() const { return lines_ ? 0 : index_count_ / 3; }
  // The centre of the mesh's bounding box in its own frame (depth-sorting translucent meshes).
  const Eigen::Vector3d& centre() const { return centre_; }

 private:
  GpuMesh() = default;
  // Also sets centre_ from the positions (every sixth float starts one).
  void Upload(const std::vector<float>& position_normal, const std::vector<unsigned>& indices);
  void Release();

  unsigned vertex_array_ = 0;
  unsigned vertex_buffer_ = 0;
  unsigned index_buffer_ = 0;
  int index_count_ = 0;
  bool lines_ = false;
  Eigen::Vector3d centre_ = Eigen::Vector3d::Zero();
};

}  // namespace ostnav::hmd
