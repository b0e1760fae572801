#pragma once
// A linked GLSL program (vertex + fragment shader) with named uniforms. Needs a current context.

#include <Eigen/Core>

#include <stdexcept>
#include <string>

namespace ostnav::hmd {

class ShaderError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class ShaderProgram {
 public:
  // Compiles and links; throws ShaderError with `name`, the stage and the driver's log.
  ShaderProgram(const std::string& name, const char* vertex_source, const char* fragment_source);
  ~ShaderProgram();
  ShaderProgram(const ShaderProgram&) = delete;
  ShaderProgram& operator=(const ShaderProgram&) = delete;

  void Use() const;
  // Setters for the program in use; a uniform the driver optimised away is ignored.
  void Set(const char* uniform, const Eigen::Matrix4f& value) const;
  void Set(const char* uniform, const Eigen::Matrix3f& value) const;
  void Set(const char* uniform, const Eigen::Vector4f& value) const;
  void Set(const char* uniform, int value) const;
  void Set(const char* uniform, float value) const;
  void Set(const char* uniform, const Eigen::Vector2f& value) const;
  void Set(const char* uniform, const Eigen::Vector3f& value) const;

 private:
  unsigned id_ = 0;
};

}  // namespace ostnav::hmd
