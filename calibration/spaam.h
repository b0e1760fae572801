#pragma once
// SPAAM eye calibration (Tuceryan & Navab 2000): the 3x4 matrix G that maps points in the HMD
// frame to display pixels of one eye, from alignments the user made between an on-screen
// crosshair and a tracked point.
//
//   [u w, v w, w]^T = G [p_hmd; 1]     (p_hmd in mm; pixels: centres at integers, top-left (0,0),
//                                       v down; see hmd_client/eye_projection.h)
//
// Solve: Hartley-normalised DLT (both point sets centred and scaled, SVD null vector,
// denormalised), then Ceres Levenberg-Marquardt on the reprojection error in pixels (optionally
// with a Huber loss), G kept on the unit sphere (its scale is free). The result is scaled so the
// third row's first three entries have unit length and signed so the alignments are in front
// (w > 0): w is then the depth of the point along the eye's viewing axis, in mm.
//
// Refused (RefusedInput, with a reason a technician can act on): fewer than 6 alignments (11
// unknowns, 2 equations each), non-finite numbers, 3D points in (nearly) one plane (e.g. all at
// one depth: the DLT is then degenerate), screen points on (nearly) one line, alignments that do
// not fit any camera with all of them in front, and (with min_depth_ratio) too little spread in
// depth.

#include "core/refused_input.h"

#include <Eigen/Core>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace ostnav {

using SpaamMatrix = Eigen::Matrix<double, 3, 4>;

// One confirmed alignment: where the tracked point was in the HMD frame when the user said the
// crosshair at `pixel` covered it.
struct SpaamAlignment {
  Eigen::Vector3d point_in_hmd = Eigen::Vector3d::Zero();  // mm
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
};

struct SpaamOptions {
  int min_alignments = 6;
  bool refine = true;  // Ceres after the DLT
  // Huber loss scale in pixels for the refinement; 0 = plain least squares.
  double huber_loss_px = 0;
  // An alignment is flagged as an outlier when its residual exceeds outlier_sigma robust standard
  // deviations (per axis, estimated from the median residual), and at least outlier_floor_px;
  // or, when outlier_px > 0, simply when it exceeds outlier_px.
  double outlier_sigma = 3.0;
  double outlier_floor_px = 1.0;
  double outlier_px = 0;
  // Re-solve once without the flagged alignments (if at least min_alignments remain).
  bool exclude_outliers = false;
  // Spread checks: the smallest singular value of the centred 3D points over the largest (below:
  // planar), and the same for the 2D pixels (below: collinear).
  double min_point_spread_ratio = 0.02;
  double min_pixel_spread_ratio = 0.02;
  // Depth check after the solve (0 = off): the farthest alignment's depth along the eye's viewing
  // axis over the nearest's must reach this. A session held at one distance (with the few
  // percent a hand wanders) passes the plane test but leaves the focal length and the eye's
  // distance poorly separated; the wizard asks for near and far (about 1.6).
  double min_depth_ratio = 0;
};

struct SpaamResult {
  SpaamMatrix matrix = SpaamMatrix::Zero();      // refined (or the DLT if refine is off)
  SpaamMatrix dlt_matrix = SpaamMatrix::Zero();  // normalised DLT, same scaling convention
  double rms_px = 0;      // of `matrix` over the alignments it was solved from
  double dlt_rms_px = 0;  // of `dlt_matrix` over the same alignments
  // Per alignment (input order): reprojection residual length in pixels, and the outlier flag.
  std::vector<double> residual_px;
  std::vector<bool> outlier;
  int outlier_count = 0;
  int used_alignments = 0;  // alignments the final matrix was solved from
  bool refined = false;
  std::string refinement_report;  // Ceres's one-line summary (empty without refinement)
  // Depth of each alignment along the eye's viewing axis through `matrix` (mm, input order).
  std::vector<double> depth_mm;
};

// Throws RefusedInput (see above).
SpaamResult SolveSpaam(const std::vector<SpaamAlignment>& alignments,
                       const SpaamOptions& options = {});

// Reprojection residual length (px) of each alignment through `matrix`; infinity for a point on
// the eye's plane or behind the eye.
std::vector<double> SpaamResiduals(const SpaamMatrix& matrix,
                                   const std::vector<SpaamAlignment>& alignments);
double RmsOf(const std::vector<double>& values);

// A saved eye calibration: the matrix with the display it belongs to.
struct SpaamCalibration {
  std::string eye;  // "left" or "right"
  int width = 0;    // display pixels of this eye
  int height = 0;
  SpaamMatrix matrix = SpaamMatrix::Zero();  // scaled and signed as SolveSpaam's
  double rms_px = 0;
  int alignments = 0;
};

// The file format's name and version, written into every file and checked on load.
inline constexpr const char* kSpaamCalibrationFormat = "ostnav-spaam-calibration";
inline constexpr int kSpaamCalibrationVersion = 1;

// JSON text: format, version, eye, width, height, matrix (12 numbers row-major), rms_px,
// alignments. Numbers in their shortest round-trip form.
std::string FormatSpaamCalibration(const SpaamCalibration& calibration);
// Writes atomically, keeping the previous file (core/atomic_file.h). Returns where the previous
// version was kept, if any.
std::optional<std::filesystem::path> SaveSpaamCalibration(const std::filesystem::path& path,
                                                          const SpaamCalibration& calibration);
// Throws ConfigError (file, field, reason) for a missing or malformed field, an unknown key, a
// wrong format or version, non-finite numbers, or a matrix whose third row is not unit length.
SpaamCalibration LoadSpaamCalibration(const std::filesystem::path& path);

}  // namespace ostnav
