#pragma once
// One eye of an optical see-through HMD as a pinhole camera, and its OpenGL matrices.
//
// Frames:
// - HMD frame: the frame of the HMD's tracked marker (what the tracker reports as HMDToTracker).
//   SPAAM calibrates against it, so the eye calibration survives head motion.
// - Eye frame (vision convention): origin at the eye's centre of projection, x right, y down,
//   z forward (into the scene). Right-handed. hmd_to_eye maps HMD points into it.
// - GL eye frame: x right, y up, looking down -z (OpenGL's camera). gl_eye = diag(1,-1,-1) * eye.
//
// Pixels (one convention everywhere in ostnav): pixel centres are at integer coordinates, the
// top-left pixel is (0,0), u grows to the right and v grows down. The display of one eye is
// width x height pixels, so u in [-0.5, width - 0.5] covers the visible area. OpenGL's window
// coordinates put the centre of that same top-left pixel at (0.5, height - 0.5) (origin at the
// bottom-left corner, y up); PixelFromGlWindow converts.
//
// SPAAM matrix G (3x4, homogeneous, arbitrary scale): [u w, v w, w]^T = G [p_hmd; 1], with p_hmd
// in millimetres. G = s K [R | t] where K is the upper-triangular intrinsic matrix and (R, t) is
// hmd_to_eye.

#include "calibration/spaam.h"  // SpaamMatrix
#include "core/rigid_transform.h"

#include <Eigen/Core>

#include <optional>

namespace ostnav {

// The display of one eye as a pinhole camera, in pixels of our convention:
//   K = [[fx, skew, cx], [0, fy, cy], [0, 0, 1]].
struct EyeIntrinsics {
  double fx = 0;
  double fy = 0;
  double skew = 0;
  double cx = 0;
  double cy = 0;
  int width = 0;  // display pixels of this eye
  int height = 0;

  Eigen::Matrix3d K() const;
};

// A pinhole eye: intrinsics plus where the eye is relative to the HMD frame.
struct EyeCamera {
  EyeIntrinsics intrinsics;
  Rigid3 hmd_to_eye = Rigid3::Identity();  // eye frame in the vision convention (see above)

  // The eye's centre of projection in the HMD frame (mm).
  Eigen::Vector3d EyeInHmd() const;
};

enum class EyeSide { kLeft, kRight };

// Decomposes G by RQ into K (positive diagonal, K(2,2) = 1) and hmd_to_eye (a rotation with
// det +1). The sign of G is chosen so that `point_in_front_in_hmd` (e.g. one of the calibration
// points) lies in front of the eye. Throws GeometryError with the reason if G is not finite, its
// left 3x3 is singular (rank below 3), or it describes a mirrored (left-handed) camera.
EyeCamera DecomposeSpaam(const SpaamMatrix& g, int width, int height,
                         const Eigen::Vector3d& point_in_front_in_hmd);

// G = K [R | t], scaled so that its third row's first three entries have unit length.
SpaamMatrix ComposeSpaam(const EyeCamera& eye);

// The pixel (our convention) of a point in the HMD frame through G; nullopt if the point is on
// the eye's plane (w == 0). The sign of G decides what is "in front": with G from ComposeSpaam
// or a SpaamCalibration, w > 0 in front; `in_front` reports it.
struct SpaamProjection {
  Eigen::Vector2d pixel;
  bool in_front = false;
};
std::optional<SpaamProjection> ProjectWithSpaam(const SpaamMatrix& g,
                                                const Eigen::Vector3d& point_in_hmd);

// An uncalibrated eye: given intrinsics, and the eye displaced by half the interpupillary
// distance along x of a "cyclopean" eye frame (vision convention, between the two eyes):
// the left eye sits at x = -ipd/2, the right at x = +ipd/2, both with the cyclopean orientation.
EyeCamera EyeFromIntrinsics(const EyeIntrinsics& intrinsics, const Rigid3& hmd_to_cyclopean_eye,
                            EyeSide side, double ipd_mm);

// The matrices a renderer hands to OpenGL for one eye. Eigen's storage is column-major, as
// glUniformMatrix4fv(..., GL_FALSE, m.cast<float>().data()) expects.
//   clip = projection * view * [p_hmd; 1]
// The viewport must be width x height pixels (glViewport(x0, y0, width, height); any origin,
// e.g. side by side), with glDepthRange(0, 1).
struct GlEyeMatrices {
  Eigen::Matrix4d projection = Eigen::Matrix4d::Identity();  // GL eye frame -> clip
  Eigen::Matrix4d view = Eigen::Matrix4d::Identity();        // HMD frame -> GL eye frame
  int width = 0;
  int height = 0;
  double near_mm = 0;
  double far_mm = 0;
};

// Throws GeometryError if near/far are not 0 < near < far (finite) or the intrinsics are not
// usable (fx, fy > 0, width, height > 0).
GlEyeMatrices GlMatricesFromEye(const EyeCamera& eye, double near_mm, double far_mm);
// Decomposes G (see DecomposeSpaam) and builds the matrices.
GlEyeMatrices GlMatricesFromSpaam(const SpaamMatrix& g, int width, int height,
                                  const Eigen::Vector3d& point_in_front_in_hmd, double near_mm,
                                  double far_mm);

// A point through the GL pipeline exactly as the GPU computes it (clip, perspective division,
// viewport transform with origin (0,0), depth range [0, 1]).
struct GlWindowPoint {
  Eigen::Vector3d window;  // x_w, y_w (GL window pixels, origin bottom-left), z_w depth in [0,1]
  bool inside_clip_volume = false;  // -w <= x,y,z <= w with w > 0: the GPU would draw it
};
std::optional<GlWindowPoint> ProjectLikeGpu(const GlEyeMatrices& gl,
                                            const Eigen::Vector3d& point_in_hmd);

// The 3x4 matrix G (HMD frame -> our pixels, w > 0 in front) that the GL matrices amount to:
// ProjectWithSpaam(SpaamFromGl(gl), p) is the pixel where the GPU draws p. Lets the halo math
// (hmd_client/uncertainty_halo.h) run on exactly the projection the renderer uses.
SpaamMatrix SpaamFromGl(const GlEyeMatrices& gl);

// GL window coordinates (origin at the bottom-left corner) -> our pixel (centres at integers,
// origin top-left, v down), for a viewport of `height` pixels. And back.
Eigen::Vector2d PixelFromGlWindow(const Eigen::Vector2d& window_xy, int height);
Eigen::Vector2d GlWindowFromPixel(const Eigen::Vector2d& pixel, int height);

}  // namespace ostnav
