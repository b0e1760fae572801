#include "calibration/spaam.h"

#include "core/atomic_file.h"
#include "core/config_reader.h"
#include "core/rigid_transform.h"

#include <ceres/ceres.h>

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>

namespace ostnav {
namespace {

// Hartley normalisation: centre the points and scale them so the mean distance from the centroid
// is sqrt(dimension). Returns the similarity as a homogeneous matrix.
template <int D>
Eigen::Matrix<double, D + 1, D + 1> NormalisingTransform(
    const std::vector<Eigen::Matrix<double, D, 1>>& points) {
  Eigen::Matrix<double, D, 1> centroid = Eigen::Matrix<double, D, 1>::Zero();
  for (const auto& p : points) centroid += p;
  centroid /= static_cast<double>(points.size());
  double mean_distance = 0;
  for (const auto& p : points) mean_distance += (p - centroid).norm();
  mean_distance /= static_cast<double>(points.size());
  const double scale = std::sqrt(static_cast<double>(D)) / mean_distance;
  Eigen::Matrix<double, D + 1, D + 1> t = Eigen::Matrix<double, D + 1, D + 1>::Identity();
  t.template topLeftCorner<D, D>() *= scale;
  t.template topRightCorner<D, 1>() = -scale * centroid;
  return t;
}

// Smallest over largest singular value of the centred points: 0 for points in a plane (3D) or on
// a line (2D), 1 for an even spread. Computed from the D x D scatter matrix (its singular values
// are the squares of the centred points'), because an SVD of the tall N x D matrix costs more
// than a minute of compile time in Eigen 3.4 and gives the same ratio here.
template <int D>
double SpreadRatio(const std::vector<Eigen::Matrix<double, D, 1>>& points) {
  Eigen::Matrix<double, D, 1> centroid = Eigen::Matrix<double, D, 1>::Zero();
  for (const auto& p : points) centroid += p;
  centroid /= static_cast<double>(points.size());
  Eigen::Matrix<double, D, D> scatter = Eigen::Matrix<double, D, D>::Zero();
  for (const auto& p : points) scatter += (p - centroid) * (p - centroid).transpose();
  const Eigen::JacobiSVD<Eigen::Matrix<double, D, D>> svd(scatter);
  const auto& s = svd.singularValues();
  return s(0) > 0 ? std::sqrt(std::max(0.0, s(D - 1)) / s(0)) : 0.0;
}

// Scales G so that |row 3 (first three entries)| = 1 and the first point is in front (w > 0);
// refuses if some points are in front and others behind (no camera sees all of them).
SpaamMatrix ScaleAndSign(SpaamMatrix g, const std::vector<SpaamAlignment>& alignments) {
  const double row_norm = g.row(2).head<3>().norm();
  if (!(row_norm > 0) || !g.allFinite()) {
    throw RefusedInput("SPAAM: the alignments do not determine a camera (degenerate solution)");
  }
  g /= row_norm;
  int in_front = 0;
  for (const SpaamAlignment& a : alignments) {
    if (g.row(2).dot(a.point_in_hmd.homogeneous()) > 0) ++in_front;
  }
  if (in_front * 2 < static_cast<int>(alignments.size())) {
    g = -g;
    in_front = static_cast<int>(alignments.size()) - in_front;
  }
  if (in_front != static_cast<int>(alignments.size())) {
    throw RefusedInput("SPAAM: the solution puts " + std::to_string(alignments.size() - in_front) +
                       " of " + std::to_string(alignments.size()) +
                       " alignments behind the eye; the alignments are inconsistent (were they "
                       "made with the other eye, or with the HMD frame lost?)");
  }
  return g;
}

struct Normalised {
  Eigen::Matrix3d pixel_t;              // pixels -> normalised 2D
  Eigen::Matrix4d point_t;              // HMD mm -> normalised 3D
  std::vector<Eigen::Vector4d> points;  // normalised, homogeneous
  std::vector<Eigen::Vector2d> pixels;  // normalised
};

Normalised Normalise(const std::vector<SpaamAlignment>& alignments) {
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector2d> pixels;
  for (const SpaamAlignment& a : alignments) {
    points.push_back(a.point_in_hmd);
    pixels.push_back(a.pixel);
  }
  Normalised n;
  n.pixel_t = NormalisingTransform<2>(pixels);
  n.point_t = NormalisingTransform<3>(points);
  for (std::size_t i = 0; i < alignments.size(); ++i) {
    n.points.push_back(n.point_t * points[i].homogeneous());
    n.pixels.push_back((n.pixel_t * pixels[i].homogeneous()).head<2>());
  }
  return n;
}

// The DLT in normalised coordinates: G_n is the right singular vector of the smallest singular
// value of the 2n x 12 system  [X^T 0 -u X^T; 0 X^T -v X^T] g = 0.
SpaamMatrix NormalisedDlt(const Normalised& n) {
  const int count = static_cast<int>(n.points.size());
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(2 * count, 12);
  for (int i = 0; i < count; ++i) {
    const Eigen::RowVector4d x = n.points[i].transpose();
    a.block<1, 4>(2 * i, 0) = x;
    a.block<1, 4>(2 * i, 8) = -n.pixels[i].x() * x;
    a.block<1, 4>(2 * i + 1, 4) = x;
    a.block<1, 4>(2 * i + 1, 8) = -n.pixels[i].y() * x;
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeFullV);
  const Eigen::VectorXd& s = svd.singularValues();
  // A second (near) null vector means a family of solutions: the configuration is degenerate.
  if (s(10) <= 1e-9 * s(0)) {
    throw RefusedInput(
        "SPAAM: the alignments are degenerate (they fit a family of cameras); "
        "spread the crosshair positions over the screen and the points in depth");
  }
  const Eigen::VectorXd g = svd.matrixV().col(11);
  SpaamMatrix gn;
  gn << g.segment<4>(0).transpose(), g.segment<4>(4).transpose(), g.segment<4>(8).transpose();
  return gn;
}

SpaamMatrix Denormalise(const SpaamMatrix& gn, const Normalised& n) {
  return n.pixel_t.inverse() * gn * n.point_t;
}

// Reprojection error in pixels, with G in normalised coordinates: the normalised residual
// divided by the pixel scale.
struct ReprojectionError {
  Eigen::Vector4d point;  // normalised, homogeneous
  Eigen::Vector2d pixel;  // normalised
  double pixels_per_unit;

  template <typename T>
  bool operator()(const T* g, T* residual) const {
    T h[3];
    for (int r = 0; r < 3; ++r) {
      h[r] = g[4 * r] * point(0) + g[4 * r + 1] * point(1) + g[4 * r + 2] * point(2) +
             g[4 * r + 3] * point(3);
    }
    residual[0] = (h[0] / h[2] - pixel.x()) * pixels_per_unit;
    residual[1] = (h[1] / h[2] - pixel.y()) * pixels_per_unit;
    return true;
  }
};

SpaamMatrix RefineNormalised(const SpaamMatrix& gn_start, const Normalised& n,
                             const SpaamOptions& options, std::string& report) {
  // Row-major 12 numbers on the unit sphere (G's scale is free, so it is fixed by the manifold).
  Eigen::Matrix<double, 12, 1> g;
  for (int r = 0; r < 3; ++r) g.segment<4>(4 * r) = gn_start.row(r).transpose();
  g.normalize();
  const double pixels_per_unit = 1.0 / n.pixel_t(0, 0);
  ceres::Problem problem;
  for (std::size_t i = 0; i < n.points.size(); ++i) {
    auto* cost = new ceres::AutoDiffCostFunction<ReprojectionError, 2, 12>(
        new ReprojectionError{n.points[i], n.pixels[i], pixels_per_unit});
    ceres::LossFunction* loss =
        options.huber_loss_px > 0 ? new ceres::HuberLoss(options.huber_loss_px) : nullptr;
    problem.AddResidualBlock(cost, loss, g.data());
  }
  problem.SetManifold(g.data(), new ceres::SphereManifold<12>());
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_QR;
  solver_options.max_num_iterations = 100;
  solver_options.function_tolerance = 1e-12;
  solver_options.parameter_tolerance = 1e-12;
  solver_options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  report = summary.BriefReport();
  SpaamMatrix gn;
  for (int r = 0; r < 3; ++r) gn.row(r) = g.segment<4>(4 * r).transpose();
  if (!summary.IsSolutionUsable() || !gn.allFinite()) {
    return gn_start;  // keep the DLT; the report says why
  }
  return gn;
}

void CheckInput(const std::vector<SpaamAlignment>& alignments, const SpaamOptions& options) {
  const int needed = std::max(6, options.min_alignments);
  if (static_cast<int>(alignments.size()) < needed) {
    throw RefusedInput("SPAAM: " + std::to_string(alignments.size()) +
                       " alignments, need at least " + std::to_string(needed) +
                       " (11 unknowns, 2 equations per alignment)");
  }
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector2d> pixels;
  for (std::size_t i = 0; i < alignments.size(); ++i) {
    if (!alignments[i].point_in_hmd.allFinite() || !alignments[i].pixel.allFinite()) {
      throw RefusedInput("SPAAM: alignment " + std::to_string(i) + " has a non-finite number");
    }
    points.push_back(alignments[i].point_in_hmd);
    pixels.push_back(alignments[i].pixel);
  }
  // Screen points first: collinear crosshairs also put the 3D points in one plane (through the
  // eye), and the crosshairs are the cause the user can act on.
  const double pixel_spread = SpreadRatio<2>(pixels);
  if (pixel_spread < options.min_pixel_spread_ratio) {
    throw RefusedInput("SPAAM: the crosshair positions lie on one line (spread ratio " +
                       FormatShortest(pixel_spread) + "); spread them over the screen");
  }
  const double point_spread = SpreadRatio<3>(points);
  if (point_spread < options.min_point_spread_ratio) {
    throw RefusedInput("SPAAM: the aligned points lie in one plane (spread ratio " +
                       FormatShortest(point_spread) +
                       "), e.g. all at one depth; align at several distances from the eye");
  }
}

// Solves from the given alignments only (input already checked).
SpaamResult SolveOnce(const std::vector<SpaamAlignment>& alignments, const SpaamOptions& options) {
  const Normalised n = Normalise(alignments);
  const SpaamMatrix gn_dlt = NormalisedDlt(n);
  SpaamResult result;
  result.dlt_matrix = ScaleAndSign(Denormalise(gn_dlt, n), alignments);
  result.matrix = result.dlt_matrix;
  if (options.refine) {
    const SpaamMatrix gn = RefineNormalised(gn_dlt, n, options, result.refinement_report);
    const SpaamMatrix refined = ScaleAndSign(Denormalise(gn, n), alignments);
    // Keep the refinement only when it does not make the plain reprojection error worse (with a
    // robust loss it may, by design, trade inlier error for outliers: then keep it too).
    if (options.huber_loss_px > 0 || RmsOf(SpaamResiduals(refined, alignments)) <=
                                         RmsOf(SpaamResiduals(result.dlt_matrix, alignments))) {
      result.matrix = refined;
      result.refined = true;
    }
  }
  result.used_alignments = static_cast<int>(alignments.size());
  return result;
}

std::vector<bool> FlagOutliers(const std::vector<double>& residuals, const SpaamOptions& options) {
  double threshold = options.outlier_px;
  if (threshold <= 0) {
    std::vector<double> sorted = residuals;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    // The length of a 2-D residual with sigma per axis is Rayleigh-distributed, median
    // sigma * sqrt(2 ln 2) = 1.1774 sigma.
    const double sigma = sorted[sorted.size() / 2] / 1.1774;
    threshold = std::max(options.outlier_sigma * sigma, options.outlier_floor_px);
  }
  std::vector<bool> flags;
  for (double r : residuals) flags.push_back(!(r <= threshold));
  return flags;
}

}  // namespace

std::vector<double> SpaamResiduals(const SpaamMatrix& matrix,
                                   const std::vector<SpaamAlignment>& alignments) {
  std::vector<double> residuals;
  for (const SpaamAlignment& a : alignments) {
    const Eigen::Vector3d h = matrix * a.point_in_hmd.homogeneous();
    residuals.push_back(h.z() > 0 ? (h.hnormalized() - a.pixel).norm()
                                  : std::numeric_limits<double>::infinity());
  }
  return residuals;
}

double RmsOf(const std::vector<double>& values) {
  if (values.empty()) return 0;
  double sum = 0;
  for (double v : values) sum += v * v;
  return std::sqrt(sum / static_cast<double>(values.size()));
}

SpaamResult SolveSpaam(const std::vector<SpaamAlignment>& alignments, const SpaamOptions& options) {
  CheckInput(alignments, options);
  SpaamResult result = SolveOnce(alignments, options);
  std::vector<bool> outlier = FlagOutliers(SpaamResiduals(result.matrix, alignments), options);
  const int outlier_count = static_cast<int>(std::count(outlier.begin(), outlier.end(), true));
  if (options.exclude_outliers && outlier_count > 0) {
    std::vector<SpaamAlignment> kept;
    for (std::size_t i = 0; i < alignments.size(); ++i) {
      if (!outlier[i]) kept.push_back(alignments[i]);
    }
    if (static_cast<int>(kept.size()) >= std::max(6, options.min_alignments)) {
      CheckInput(kept, options);
      result = SolveOnce(kept, options);
    }
  }
  result.residual_px = SpaamResiduals(result.matrix, alignments);
  std::vector<double> used_residuals;
  std::vector<double> used_dlt_residuals;
  const std::vector<double> dlt_residuals = SpaamResiduals(result.dlt_matrix, alignments);
  for (std::size_t i = 0; i < alignments.size(); ++i) {
    if (!options.exclude_outliers || !outlier[i] ||
        result.used_alignments == static_cast<int>(alignments.size())) {
      used_residuals.push_back(result.residual_px[i]);
      used_dlt_residuals.push_back(dlt_residuals[i]);
    }
  }
  result.rms_px = RmsOf(used_residuals);
  result.dlt_rms_px = RmsOf(used_dlt_residuals);
  // The third row has unit length and points in front have w > 0: w is the depth in mm.
  for (const SpaamAlignment& a : alignments) {
    result.depth_mm.push_back(result.matrix.row(2).dot(a.point_in_hmd.homogeneous()));
  }
  if (options.min_depth_ratio > 0) {
    const auto [nearest, farthest] =
        std::minmax_element(result.depth_mm.begin(), result.depth_mm.end());
    const double ratio = *farthest / *nearest;
    if (!(ratio >= options.min_depth_ratio)) {
      throw RefusedInput("SPAAM: the aligned points are all at about one depth (" +
                         FormatShortest(std::round(*nearest)) + " to " +
                         FormatShortest(std::round(*farthest)) + " mm from the eye, ratio " +
                         FormatShortest(std::round(ratio * 100) / 100) + ", need " +
                         FormatShortest(options.min_depth_ratio) +
                         "); align near (about 250 mm) and far (arm's length)");
    }
  }
  result.outlier = std::move(outlier);
  result.outlier_count = outlier_count;
  return result;
}

std::string FormatSpaamCalibration(const SpaamCalibration& c) {
  std::string text = "{\n  \"format\": \"";
  text += kSpaamCalibrationFormat;
  text += "\",\n  \"version\": ";
  text += std::to_string(kSpaamCalibrationVersion);
  text += ",\n  \"eye\": \"";
  text += c.eye;
  text += "\",\n  \"width\": ";
  text += std::to_string(c.width);
  text += ",\n  \"height\": ";
  text += std::to_string(c.height);
  text += ",\n  \"matrix\": [";
  for (int r = 0; r < 3; ++r) {
    text += "\n    ";
    for (int col = 0; col < 4; ++col) {
      text += FormatShortest(c.matrix(r, col));
      if (r < 2 || col < 3) text += ", ";
    }
  }
  text += "\n  ],\n  \"rms_px\": ";
  text += FormatShortest(c.rms_px);
  text += ",\n  \"alignments\": ";
  text += std::to_string(c.alignments);
  text += "\n}\n";
  return text;
}

std::optional<std::filesystem::path> SaveSpaamCalibration(const std::filesystem::path& path,
                                                          const SpaamCalibration& calibration) {
  if (calibration.eye != "left" && calibration.eye != "right") {
    throw std::invalid_argument("SaveSpaamCalibration: eye must be \"left\" or \"right\"");
  }
  if (!calibration.matrix.allFinite()) {
    throw std::invalid_argument("SaveSpaamCalibration: the matrix is not finite");
  }
  return WriteFileAtomically(path, FormatSpaamCalibration(calibration), /*keep_previous=*/true);
}

SpaamCalibration LoadSpaamCalibration(const std::filesystem::path& path) {
  const ConfigNode root = LoadConfigFile(path);
  root.Required<std::string>("format", OneOf({kSpaamCalibrationFormat}));
  root.Required<int>("version", OneOf({kSpaamCalibrationVersion}));
  SpaamCalibration c;
  c.eye = root.Required<std::string>("eye", OneOf({"left", "right"}));
  c.width = root.Required<int>("width", AtLeast(1));
  c.height = root.Required<int>("height", AtLeast(1));
  const std::vector<double> numbers = root.Required<std::vector<double>>("matrix");
  if (numbers.size() != 12) {
    root.FailAt("matrix",
                "expected 12 numbers (3x4 row-major), found " + std::to_string(numbers.size()));
  }
  for (int i = 0; i < 12; ++i) c.matrix(i / 4, i % 4) = numbers[i];
  if (!c.matrix.allFinite()) root.FailAt("matrix", "numbers must be finite");
  if (std::abs(c.matrix.row(2).head<3>().norm() - 1.0) > 1e-6) {
    root.FailAt("matrix", "third row's first three numbers must have unit length (as saved)");
  }
  c.rms_px = root.Required<double>("rms_px", InRange(0.0, 1e6));
  c.alignments = root.Required<int>("alignments", AtLeast(0));
  root.RejectUnknownKeys();
  return c;
}

}  // namespace ostnav
