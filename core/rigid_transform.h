#pragma once
// Rigid transforms and their conversions at the edges of the system.
//
// A rigid transform named AToB maps a point given in frame A into frame B:
//   p_B = a_to_b * p_A,   and compositions read right to left:
//   stylus_tip_to_reference = reference_to_tracker.inverse() * stylus_to_tracker * tip_to_stylus.
// Units are millimetres and radians. Quaternions are stored by Eigen inside and written in NDI's
// order (q0 = w, qx, qy, qz) at the device boundary.
//
// Inputs from outside (devices, files, users) are checked, never silently repaired: a quaternion
// whose norm is far from 1 or a rotation matrix that is not orthonormal is an error. Rounding
// noise within the stated tolerances is projected back onto a rotation.

#include <Eigen/Geometry>

#include <array>
#include <stdexcept>
#include <string>
#include <string_view>

namespace ostnav {

using Rigid3 = Eigen::Isometry3d;

class GeometryError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// |‖q‖ - 1| above this is not rounding (NDI's text replies carry four decimals per component).
inline constexpr double kQuaternionNormTolerance = 1e-3;
// max |RᵀR - I| above this is not a rotation. Real PLUS recordings with six significant digits
// reach 2.5e-4 (Prostate10_tracker.igs.mha); a 1 % scale error gives 2e-2.
inline constexpr double kOrthonormalityTolerance = 1e-3;

// NDI's seven numbers: q0 qx qy qz (unit quaternion, q0 = w) then tx ty tz in millimetres.
using NdiPose = std::array<double, 7>;

// Throws GeometryError if the quaternion is not unit within kQuaternionNormTolerance or any
// number is not finite.
Rigid3 FromNdi(const NdiPose& q0_qx_qy_qz_tx_ty_tz);
// The quaternion is written with q0 >= 0 (q and -q are the same rotation; NDI reports q0 >= 0).
NdiPose ToNdi(const Rigid3& transform);

// Checks that `r` is a rotation (orthonormal, det +1, finite) within `tolerance`; returns an empty
// string if it is, otherwise the reason.
std::string RotationProblem(const Eigen::Matrix3d& r, double tolerance = kOrthonormalityTolerance);

// Builds a rigid transform from a 4x4 homogeneous matrix. Throws GeometryError if the upper-left
// 3x3 is not a rotation within `tolerance`, or the last row is not 0 0 0 1.
Rigid3 FromMatrix(const Eigen::Matrix4d& m, double tolerance = kOrthonormalityTolerance);

// PLUS's 16 row-major numbers (translation in elements 3, 7, 11; last row 0 0 0 1).
using RowMajor16 = std::array<double, 16>;
Eigen::Matrix4d MatrixFromRowMajor(const RowMajor16& values);
RowMajor16 RowMajorFromMatrix(const Eigen::Matrix4d& m);
Rigid3 FromRowMajor(const RowMajor16& values, double tolerance = kOrthonormalityTolerance);
RowMajor16 ToRowMajor(const Rigid3& transform);

// Text as PLUS writes it: 16 numbers separated by single spaces, each in its shortest form that
// reads back to the same double.
std::string FormatRowMajor(const Eigen::Matrix4d& m);
// Parses exactly 16 whitespace-separated numbers. Throws GeometryError naming what is wrong (too
// few or too many numbers, a token that is not a number). No rigidity check: see FromMatrix.
Eigen::Matrix4d ParseRowMajor(std::string_view text);

// Axis-angle: the rotation vector (unit axis times angle in radians).
Rigid3 FromRotationVector(const Eigen::Vector3d& rotation_vector_rad,
                          const Eigen::Vector3d& translation_mm = Eigen::Vector3d::Zero());
Eigen::Vector3d ToRotationVector(const Eigen::Matrix3d& rotation);

// The angle of the rotation that takes `a` onto `b` (radians, in [0, pi]).
double RotationAngleBetween(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);

// Formats a number in its shortest round-trip form ("60.6", "0.9999778358309198", "1e-07").
std::string FormatShortest(double value);

inline double DegreesFromRadians(double rad) {
  return rad * 180.0 / 3.14159265358979323846;
}
inline double RadiansFromDegrees(double deg) {
  return deg * 3.14159265358979323846 / 180.0;
}

}  // namespace ostnav
