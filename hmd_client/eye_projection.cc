#include "hmd_client/eye_projection.h"

#include <Eigen/LU>
#include <Eigen/QR>

#include <cmath>
#include <string>

namespace ostnav {
namespace {

// The vision eye frame (y down, z forward) seen from OpenGL's eye frame (y up, looking down -z).
Eigen::Matrix4d GlEyeFromVisionEye() {
  return Eigen::Vector4d(1, -1, -1, 1).asDiagonal();
}

std::string IntrinsicsProblem(const EyeIntrinsics& k) {
  if (!std::isfinite(k.fx) || !std::isfinite(k.fy) || !std::isfinite(k.skew) ||
      !std::isfinite(k.cx) || !std::isfinite(k.cy)) {
    return "intrinsics are not finite";
  }
  if (k.fx <= 0 || k.fy <= 0) {
    return "focal lengths must be positive";
  }
  if (k.width <= 0 || k.height <= 0) {
    return "display size must be positive";
  }
  return {};
}

}  // namespace

Eigen::Matrix3d EyeIntrinsics::K() const {
  Eigen::Matrix3d k;
  k << fx, skew, cx, 0, fy, cy, 0, 0, 1;
  return k;
}

Eigen::Vector3d EyeCamera::EyeInHmd() const {
  return hmd_to_eye.inverse().translation();
}

EyeCamera DecomposeSpaam(const SpaamMatrix& g_in, int width, int height,
                         const Eigen::Vector3d& point_in_front_in_hmd) {
  if (!g_in.allFinite() || !point_in_front_in_hmd.allFinite()) {
    throw GeometryError("SPAAM matrix: not finite");
  }
  if (width <= 0 || height <= 0) {
    throw GeometryError("SPAAM matrix: display size must be positive");
  }
  SpaamMatrix g = g_in;
  const double w = g.row(2).head<3>().dot(point_in_front_in_hmd) + g(2, 3);
  if (w == 0) {
    throw GeometryError("SPAAM matrix: the reference point lies on the eye's plane");
  }
  if (w < 0) {
    g = -g;  // G is defined up to scale, sign included: choose the one with the point in front
  }
  const Eigen::Matrix3d m = g.leftCols<3>();
  const double scale = m.cwiseAbs().maxCoeff();
  if (scale == 0 || std::abs(m.determinant()) <= 1e-12 * scale * scale * scale) {
    throw GeometryError("SPAAM matrix: left 3x3 is singular (rank below 3)");
  }

  // RQ of m from QR of the row-reversed transpose: with P the exchange matrix and
  // (P m)^T = Q U, m = (P U^T P)(P Q^T), where P U^T P is upper triangular.
  Eigen::Matrix3d p;
  p << 0, 0, 1, 0, 1, 0, 1, 0, 0;
  const Eigen::HouseholderQR<Eigen::Matrix3d> qr((p * m).transpose());
  const Eigen::Matrix3d q = qr.householderQ();
  const Eigen::Matrix3d u = qr.matrixQR().triangularView<Eigen::Upper>();
  Eigen::Matrix3d k = p * u.transpose() * p;
  Eigen::Matrix3d r = p * q.transpose();
  // Positive diagonal of K: K D and D R with D = diag(sign K_ii) (D D = I).
  const Eigen::Vector3d signs(k(0, 0) < 0 ? -1 : 1, k(1, 1) < 0 ? -1 : 1, k(2, 2) < 0 ? -1 : 1);
  k = k * signs.asDiagonal();
  r = signs.asDiagonal() * r;
  if (r.determinant() < 0) {
    throw GeometryError("SPAAM matrix: describes a mirrored (left-handed) camera");
  }
  const double k22 = k(2, 2);
  k /= k22;
  const Eigen::Vector3d t = k.inverse() * (g.col(3) / k22);

  EyeCamera eye;
  eye.intrinsics.fx = k(0, 0);
  eye.intrinsics.fy = k(1, 1);
  eye.intrinsics.skew = k(0, 1);
  eye.intrinsics.cx = k(0, 2);
  eye.intrinsics.cy = k(1, 2);
  eye.intrinsics.width = width;
  eye.intrinsics.height = height;
  eye.hmd_to_eye = Rigid3::Identity();
  eye.hmd_to_eye.linear() = r;
  eye.hmd_to_eye.translation() = t;
  return eye;
}

SpaamMatrix ComposeSpaam(const EyeCamera& eye) {
  return eye.intrinsics.K() * eye.hmd_to_eye.matrix().topRows<3>();
}

std::optional<SpaamProjection> ProjectWithSpaam(const SpaamMatrix& g,
                                                const Eigen::Vector3d& point_in_hmd) {
  const Eigen::Vector3d h = g * point_in_hmd.homogeneous();
  if (h.z() == 0 || !h.allFinite()) {
    return std::nullopt;
  }
  return SpaamProjection{h.hnormalized(), h.z() > 0};
}

EyeCamera EyeFromIntrinsics(const EyeIntrinsics& intrinsics, const Rigid3& hmd_to_cyclopean_eye,
                            EyeSide side, double ipd_mm) {
  const double half = 0.5 * ipd_mm * (side == EyeSide::kLeft ? -1.0 : 1.0);
  EyeCamera eye;
  eye.intrinsics = intrinsics;
  // The eye sits at (half, 0, 0) in the cyclopean frame, so cyclopean points shift by -half.
  eye.hmd_to_eye = Eigen::Translation3d(-half, 0, 0) * hmd_to_cyclopean_eye;
  return eye;
}

GlEyeMatrices GlMatricesFromEye(const EyeCamera& eye, double near_mm, double far_mm) {
  if (!std::isfinite(near_mm) || !std::isfinite(far_mm) || near_mm <= 0 || far_mm <= near_mm) {
    throw GeometryError("eye projection: need 0 < near < far");
  }
  if (const std::string problem = IntrinsicsProblem(eye.intrinsics); !problem.empty()) {
    throw GeometryError("eye projection: " + problem);
  }
  const EyeIntrinsics& k = eye.intrinsics;
  const double w = k.width;
  const double h = k.height;
  // Derived from u = (fx x + s y + cx z) / z in the vision eye frame, (x, y, z) = (X, -Y, -Z) of
  // the GL eye frame, and x_w = u + 0.5 = (ndc_x + 1) w / 2, y_w = h - 0.5 - v = (ndc_y + 1) h / 2.
  GlEyeMatrices gl;
  gl.projection.setZero();
  gl.projection(0, 0) = 2 * k.fx / w;
  gl.projection(0, 1) = -2 * k.skew / w;
  gl.projection(0, 2) = 1 - (2 * k.cx + 1) / w;
  gl.projection(1, 1) = 2 * k.fy / h;
  gl.projection(1, 2) = (2 * k.cy + 1) / h - 1;
  gl.projection(2, 2) = -(far_mm + near_mm) / (far_mm - near_mm);
  gl.projection(2, 3) = -2 * far_mm * near_mm / (far_mm - near_mm);
  gl.projection(3, 2) = -1;
  gl.view = GlEyeFromVisionEye() * eye.hmd_to_eye.matrix();
  gl.width = k.width;
  gl.height = k.height;
  gl.near_mm = near_mm;
  gl.far_mm = far_mm;
  return gl;
}

GlEyeMatrices GlMatricesFromSpaam(const SpaamMatrix& g, int width, int height,
                                  const Eigen::Vector3d& point_in_front_in_hmd, double near_mm,
                                  double far_mm) {
  return GlMatricesFromEye(DecomposeSpaam(g, width, height, point_in_front_in_hmd), near_mm,
                           far_mm);
}

std::optional<GlWindowPoint> ProjectLikeGpu(const GlEyeMatrices& gl,
                                            const Eigen::Vector3d& point_in_hmd) {
  const Eigen::Vector4d clip = gl.projection * gl.view * point_in_hmd.homogeneous();
  if (clip.w() == 0 || !clip.allFinite()) {
    return std::nullopt;
  }
  const Eigen::Vector3d ndc = clip.head<3>() / clip.w();
  GlWindowPoint out;
  out.window.x() = (ndc.x() + 1) * 0.5 * gl.width;
  out.window.y() = (ndc.y() + 1) * 0.5 * gl.height;
  out.window.z() = (ndc.z() + 1) * 0.5;
  out.inside_clip_volume = clip.w() > 0 && (clip.head<3>().cwiseAbs().array() <= clip.w()).all();
  return out;
}

Eigen::Vector2d PixelFromGlWindow(const Eigen::Vector2d& window_xy, int height) {
  return {window_xy.x() - 0.5, height - 0.5 - window_xy.y()};
}

Eigen::Vector2d GlWindowFromPixel(const Eigen::Vector2d& pixel, int height) {
  return {pixel.x() + 0.5, height - 0.5 - pixel.y()};
}

SpaamMatrix SpaamFromGl(const GlEyeMatrices& gl) {
  // clip = P V p; window x = (x/w + 1) W / 2, pixel u = x_window - 0.5; window y likewise, and
  // v = H - 0.5 - y_window. Multiplied through by w = clip.w, these are linear in clip.
  const Eigen::Matrix4d clip_from_hmd = gl.projection * gl.view;
  const double w = gl.width;
  const double h = gl.height;
  Eigen::Matrix3d pixel_from_clip;           // acting on (clip.x, clip.y, clip.w)
  pixel_from_clip << w / 2, 0, w / 2 - 0.5,  //
      0, -h / 2, h / 2 - 0.5,                //
      0, 0, 1;
  Eigen::Matrix<double, 3, 4> xyw;
  xyw.row(0) = clip_from_hmd.row(0);
  xyw.row(1) = clip_from_hmd.row(1);
  xyw.row(2) = clip_from_hmd.row(3);
  return pixel_from_clip * xyw;
}

}  // namespace ostnav
