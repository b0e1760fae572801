#include "core/rigid_transform.h"

#include <Eigen/SVD>

#include <charconv>
#include <cmath>
#include <sstream>

namespace ostnav {
namespace {

// The nearest rotation (in the Frobenius sense) to a matrix already known to be close to one.
Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& m) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * d * svd.matrixV().transpose();
}

}  // namespace

Rigid3 FromNdi(const NdiPose& v) {
  for (double x : v) {
    if (!std::isfinite(x)) throw GeometryError("NDI pose has a number that is not finite");
  }
  const Eigen::Quaterniond q(v[0], v[1], v[2], v[3]);
  const double norm = q.norm();
  if (std::abs(norm - 1.0) > kQuaternionNormTolerance) {
    throw GeometryError("NDI quaternion is not unit: norm " + FormatShortest(norm) +
                        " (tolerance " + FormatShortest(kQuaternionNormTolerance) + ")");
  }
  Rigid3 t = Rigid3::Identity();
  t.linear() = q.normalized().toRotationMatrix();
  t.translation() = Eigen::Vector3d(v[4], v[5], v[6]);
  return t;
}

NdiPose ToNdi(const Rigid3& transform) {
  Eigen::Quaterniond q(transform.rotation());
  q.normalize();
  if (q.w() < 0) q.coeffs() *= -1.0;
  const Eigen::Vector3d t = transform.translation();
  return {q.w(), q.x(), q.y(), q.z(), t.x(), t.y(), t.z()};
}

std::string RotationProblem(const Eigen::Matrix3d& r, double tolerance) {
  if (!r.allFinite()) return "rotation has a number that is not finite";
  const double off = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (off > tolerance) {
    return "rotation is not orthonormal: max |R^T R - I| = " + FormatShortest(off) +
           " (tolerance " + FormatShortest(tolerance) + ")";
  }
  const double det = r.determinant();
  if (det < 0) return "rotation is a reflection: det = " + FormatShortest(det);
  return {};
}

Rigid3 FromMatrix(const Eigen::Matrix4d& m, double tolerance) {
  if (!m.allFinite()) throw GeometryError("matrix has a number that is not finite");
  const Eigen::RowVector4d last = m.row(3);
  if ((last - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9) {
    throw GeometryError("last row is not 0 0 0 1");
  }
  const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  if (std::string problem = RotationProblem(r, tolerance); !problem.empty()) {
    throw GeometryError(problem);
  }
  Rigid3 t = Rigid3::Identity();
  t.linear() = NearestRotation(r);
  t.translation() = m.topRightCorner<3, 1>();
  return t;
}

Eigen::Matrix4d MatrixFromRowMajor(const RowMajor16& v) {
  Eigen::Matrix4d m;
  for (int row = 0; row < 4; ++row) {
    for (int col = 0; col < 4; ++col) m(row, col) = v[4 * row + col];
  }
  return m;
}

RowMajor16 RowMajorFromMatrix(const Eigen::Matrix4d& m) {
  RowMajor16 v;
  for (int row = 0; row < 4; ++row) {
    for (int col = 0; col < 4; ++col) v[4 * row + col] = m(row, col);
  }
  return v;
}

Rigid3 FromRowMajor(const RowMajor16& values, double tolerance) {
  return FromMatrix(MatrixFromRowMajor(values), tolerance);
}

RowMajor16 ToRowMajor(const Rigid3& transform) {
  return RowMajorFromMatrix(transform.matrix());
}

std::string FormatShortest(double value) {
  if (value == 0.0) return "0";  // also turns -0 into 0
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return std::string(buffer, result.ptr);
}

std::string FormatRowMajor(const Eigen::Matrix4d& m) {
  std::string out;
  const RowMajor16 v = RowMajorFromMatrix(m);
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i > 0) out += ' ';
    out += FormatShortest(v[i]);
  }
  return out;
}

Eigen::Matrix4d ParseRowMajor(std::string_view text) {
  RowMajor16 v{};
  std::size_t count = 0;
  std::size_t pos = 0;
  while (true) {
    while (pos < text.size() && std::isspace(static_cast<unsigned char>(text[pos]))) ++pos;
    if (pos >= text.size()) break;
    std::size_t end = pos;
    while (end < text.size() && !std::isspace(static_cast<unsigned char>(text[end]))) ++end;
    const std::string_view token = text.substr(pos, end - pos);
    if (count == 16) throw GeometryError("more than 16 numbers in a 4x4 matrix");
    double value = 0;
    const auto result = std::from_chars(token.data(), token.data() + token.size(), value);
    if (result.ec != std::errc() || result.ptr != token.data() + token.size()) {
      throw GeometryError("matrix element " + std::to_string(count) + " is not a number: '" +
                          std::string(token) + "'");
    }
    v[count++] = value;
    pos = end;
  }
  if (count != 16) {
    throw GeometryError("expected 16 numbers in a 4x4 matrix, found " + std::to_string(count));
  }
  return MatrixFromRowMajor(v);
}

Rigid3 FromRotationVector(const Eigen::Vector3d& rotation_vector_rad,
                          const Eigen::Vector3d& translation_mm) {
  Rigid3 t = Rigid3::Identity();
  const double angle = rotation_vector_rad.norm();
  if (angle > 0) t.linear() = Eigen::AngleAxisd(angle, rotation_vector_rad / angle).matrix();
  t.translation() = translation_mm;
  return t;
}

Eigen::Vector3d ToRotationVector(const Eigen::Matrix3d& rotation) {
  const Eigen::AngleAxisd aa(rotation);
  return aa.axis() * aa.angle();
}

double RotationAngleBetween(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}

}  // namespace ostnav
