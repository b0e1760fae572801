#include "hmd_client/gpu_mesh.h"

#include "hmd_client/gl.h"

#include <Eigen/Geometry>

namespace ostnav::hmd {

GpuMesh GpuMesh::Triangles(const registration::TriangleMesh& mesh) {
  std::vector<Eigen::Vector3d> normals(mesh.vertices.size(), Eigen::Vector3d::Zero());
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d& a = mesh.vertices[t[0]];
    // The cross product's length is twice the area: larger triangles weigh more.
    const Eigen::Vector3d n = (mesh.vertices[t[1]] - a).cross(mesh.vertices[t[2]] - a);
    for (int corner : t) normals[corner] += n;
  }
  std::vector<float> position_normal;
  position_normal.reserve(mesh.vertices.size() * 6);
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector3d n = normals[i].norm() > 0 ? normals[i].normalized() : normals[i];
    for (int k = 0; k < 3; ++k) position_normal.push_back(static_cast<float>(mesh.vertices[i][k]));
    for (int k = 0; k < 3; ++k) position_normal.push_back(static_cast<float>(n[k]));
  }
  std::vector<unsigned> indices;
  indices.reserve(mesh.triangles.size() * 3);
  for (const auto& t : mesh.triangles) {
    for (int corner : t) indices.push_back(static_cast<unsigned>(corner));
  }
  GpuMesh gpu;
  gpu.Upload(position_normal, indices);
  return gpu;
}

GpuMesh GpuMesh::Lines(const std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>>& segments) {
  std::vector<float> position_normal;
  std::vector<unsigned> indices;
  for (const auto& [a, b] : segments) {
    for (const Eigen::Vector3d* p : {&a, &b}) {
      for (int k = 0; k < 3; ++k) position_normal.push_back(static_cast<float>((*p)[k]));
      for (int k = 0; k < 3; ++k) position_normal.push_back(0.0f);  // lines are drawn unlit
      indices.push_back(static_cast<unsigned>(indices.size()));
    }
  }
  GpuMesh gpu;
  gpu.lines_ = true;
  gpu.Upload(position_normal, indices);
  return gpu;
}

void GpuMesh::Upload(const std::vector<float>& position_normal,
                     const std::vector<unsigned>& indices) {
  if (position_normal.size() >= 6) {
    Eigen::Vector3d low = Eigen::Vector3d::Constant(1e300);
    Eigen::Vector3d high = -low;
    for (std::size_t i = 0; i + 2 < position_normal.size(); i += 6) {
      const Eigen::Vector3d p(position_normal[i], position_normal[i + 1], position_normal[i + 2]);
      low = low.cwiseMin(p);
      high = high.cwiseMax(p);
    }
    centre_ = 0.5 * (low + high);
  }
  glGenVertexArrays(1, &vertex_array_);
  glGenBuffers(1, &vertex_buffer_);
  glGenBuffers(1, &index_buffer_);
  glBindVertexArray(vertex_array_);
  glBindBuffer(GL_ARRAY_BUFFER, vertex_buffer_);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(position_normal.size() * sizeof(float)),
               position_normal.data(), GL_STATIC_DRAW);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, index_buffer_);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(indices.size() * sizeof(unsigned)),
               indices.data(), GL_STATIC_DRAW);
  const GLsizei stride = 6 * sizeof(float);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, stride, nullptr);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, stride,
                        reinterpret_cast<const void*>(3 * sizeof(float)));
  glBindVertexArray(0);
  index_count_ = static_cast<int>(indices.size());
}

void GpuMesh::Draw() const {
  glBindVertexArray(vertex_array_);
  glDrawElements(lines_ ? GL_LINES : GL_TRIANGLES, index_count_, GL_UNSIGNED_INT, nullptr);
  glBindVertexArray(0);
}

void GpuMesh::Release() {
  if (vertex_array_ != 0) glDeleteVertexArrays(1, &vertex_array_);
  if (vertex_buffer_ != 0) glDeleteBuffers(1, &vertex_buffer_);
  if (index_buffer_ != 0) glDeleteBuffers(1, &index_buffer_);
  vertex_array_ = vertex_buffer_ = index_buffer_ = 0;
}

GpuMesh::GpuMesh(GpuMesh&& other) noexcept {
  *this = std::move(other);
}

GpuMesh& GpuMesh::operator=(GpuMesh&& other) noexcept {
  if (this != &other) {
    Release();
    vertex_array_ = std::exchange(other.vertex_array_, 0u);
    vertex_buffer_ = std::exchange(other.vertex_buffer_, 0u);
    index_buffer_ = std::exchange(other.index_buffer_, 0u);
    index_count_ = std::exchange(other.index_count_, 0);
    lines_ = other.lines_;
    centre_ = other.centre_;
  }
  return *this;
}

GpuMesh::~GpuMesh() {
  Release();
}

}  // namespace ostnav::hmd
