#include "calibration/pivot_calibration.h"

#include "calibration/usable_poses.h"

#include "core/refused_input.h"
#include "core/rigid_transform.h"

#include <Eigen/QR>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>

namespace ostnav::calibration {
namespace {

using Indices = std::vector<std::size_t>;

std::string Mm(double value) {
  return FormatShortest(std::round(value * 1000) / 1000) + " mm";
}
std::string Deg(double value) {
  return FormatShortest(std::round(value * 100) / 100) + " deg";
}

void CheckOptions(const PivotOptions& o) {
  auto require = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("PivotOptions: ") + what);
  };
  require(o.min_usable_poses >= 3, "min_usable_poses must be at least 3");
  require(o.min_rotation_spread_deg >= 0, "min_rotation_spread_deg must not be negative");
  require(o.min_normalized_singular_value >= 0, "min_normalized_singular_value must be >= 0");
  require(o.inlier_threshold_mm > 0, "inlier_threshold_mm must be positive");
  require(o.ransac_iterations >= 1, "ransac_iterations must be at least 1");
  require(o.rejection_sigmas > 0, "rejection_sigmas must be positive");
  require(o.poor_rms_mm > 0, "poor_rms_mm must be positive");
  require(o.min_inlier_fraction >= 0 && o.min_inlier_fraction <= 1,
          "min_inlier_fraction must be in [0, 1]");
}

// The rotations' chordal mean and the stacked system's conditioning come from one 3x3 SVD of
// S = sum R_i. The normal matrix of [R_i | -I] is [[nI, -S^T], [-S, nI]], whose eigenvalues are
// n +- sigma_k(S), so the system's singular values are sqrt(n +- sigma_k(S)) exactly.
struct RotationSummary {
  Eigen::Matrix3d mean_rotation = Eigen::Matrix3d::Identity();
  double smallest_singular_value = 0;
  double largest_singular_value = 0;
};

template <typename Rotations>
RotationSummary SummarizeRotations(const Rotations& rotation_of, std::size_t n) {
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  for (std::size_t k = 0; k < n; ++k) sum += rotation_of(k);
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(sum, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  RotationSummary summary;
  summary.mean_rotation = svd.matrixU() * d * svd.matrixV().transpose();
  const double n_d = static_cast<double>(n);
  const double s_max = svd.singularValues()(0);
  summary.smallest_singular_value = std::sqrt(std::max(0.0, n_d - s_max));
  summary.largest_singular_value = std::sqrt(n_d + s_max);
  return summary;
}

double SpreadDeg(const std::vector<Rigid3>& poses, const Indices& subset,
                 const Eigen::Matrix3d& mean_rotation) {
  double spread = 0;
  for (std::size_t k : subset) {
    spread = std::max(spread, RotationAngleBetween(poses[k].linear(), mean_rotation));
  }
  return DegreesFromRadians(spread);
}

RotationSummary SummarizeSubset(const std::vector<Rigid3>& poses, const Indices& subset) {
  return SummarizeRotations(
      [&](std::size_t k) -> Eigen::Matrix3d { return poses[subset[k]].linear(); }, subset.size());
}

double Residual(const Rigid3& pose, const PivotEstimate& e) {
  return (pose.linear() * e.tip_in_tool_mm + pose.translation() - e.pivot_in_reference_mm).norm();
}

std::vector<double> Residuals(const std::vector<Rigid3>& poses, const PivotEstimate& e) {
  std::vector<double> out(poses.size());
  for (std::size_t k = 0; k < poses.size(); ++k) out[k] = Residual(poses[k], e);
  return out;
}

// Least squares of [R_i | -I] [p_tip; p_pivot] = -t_i over `subset`, by column-pivoting QR.
// Its rank and conditioning were checked before, exactly, from the rotations (RotationSummary).
PivotEstimate SolveAlgebraic(const std::vector<Rigid3>& poses, const Indices& subset) {
  const Eigen::Index n = static_cast<Eigen::Index>(subset.size());
  Eigen::MatrixXd a(3 * n, 6);
  Eigen::VectorXd b(3 * n);
  for (Eigen::Index k = 0; k < n; ++k) {
    const Rigid3& pose = poses[subset[static_cast<std::size_t>(k)]];
    a.block<3, 3>(3 * k, 0) = pose.linear();
    a.block<3, 3>(3 * k, 3) = -Eigen::Matrix3d::Identity();
    b.segment<3>(3 * k) = -pose.translation();
  }
  const Eigen::Matrix<double, 6, 1> x = a.colPivHouseholderQr().solve(b);
  PivotEstimate e;
  e.tip_in_tool_mm = x.head<3>();
  e.pivot_in_reference_mm = x.tail<3>();
  return e;
}

// Sphere through the tool origins t_i (centre = pivot, radius = |p_tip|): an algebraic (Kasa)
// fit, refined by Gauss-Newton on the geometric distances | |t_i - c| - r |. The tip then follows
// from the rotations: p_tip = mean R_i^T (c - t_i).
PivotEstimate SolveSphereFit(const std::vector<Rigid3>& poses) {
  const Eigen::Index n = static_cast<Eigen::Index>(poses.size());
  Eigen::Vector3d mean_origin = Eigen::Vector3d::Zero();
  for (const Rigid3& pose : poses) mean_origin += pose.translation();
  mean_origin /= static_cast<double>(n);

  // 2 q.c + k = |q|^2 with q = t - mean, k = r^2 - |c|^2.
  Eigen::MatrixXd a(n, 4);
  Eigen::VectorXd b(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    const Eigen::Vector3d q = poses[static_cast<std::size_t>(k)].translation() - mean_origin;
    a.row(k) << 2 * q.transpose(), 1.0;
    b(k) = q.squaredNorm();
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::Vector4d sv = svd.singularValues();
  // Scale: a row is (2q, 1) with |q| ~ the radius; a flat point cloud leaves one direction empty.
  if (!(sv(3) > 1e-6 * sv(0))) {
    throw RefusedInput(
        "pivot sphere fit: the tool origins lie on a plane or a line, so no sphere is defined; "
        "tilt the tool in more directions around the pivot");
  }
  const Eigen::Vector4d x = svd.solve(b);
  Eigen::Vector3d centre = x.head<3>();
  double radius = std::sqrt(std::max(0.0, x(3) + centre.squaredNorm()));

  for (int iteration = 0; iteration < 50; ++iteration) {
    Eigen::Matrix4d jtj = Eigen::Matrix4d::Zero();
    Eigen::Vector4d jtr = Eigen::Vector4d::Zero();
    for (const Rigid3& pose : poses) {
      const Eigen::Vector3d q = pose.translation() - mean_origin - centre;
      const double distance = q.norm();
      if (distance == 0) continue;
      Eigen::Vector4d j;
      j << -q / distance, -1.0;
      jtj += j * j.transpose();
      jtr += j * (distance - radius);
    }
    const Eigen::Vector4d step = -jtj.ldlt().solve(jtr);
    if (!step.allFinite()) break;
    centre += step.head<3>();
    radius += step(3);
    if (step.norm() < 1e-12 * (1 + centre.norm())) break;
  }

  PivotEstimate e;
  e.pivot_in_reference_mm = mean_origin + centre;
  for (const Rigid3& pose : poses) {
    e.tip_in_tool_mm += pose.linear().transpose() * (e.pivot_in_reference_mm - pose.translation());
  }
  e.tip_in_tool_mm /= static_cast<double>(n);
  return e;
}

// The same least squares for a minimal sample, with p_pivot eliminated: p_pivot is the mean of
// R_i p_tip + t_i, so sum (R_i - Rm)^T (R_i - Rm) p_tip = -sum (R_i - Rm)^T (t_i - tm), with Rm and
// tm the means. A 3x3 solve, fast enough to run for every RANSAC sample.
PivotEstimate SolveMinimal(const std::vector<Rigid3>& poses, const Indices& sample) {
  Eigen::Matrix3d mean_rotation = Eigen::Matrix3d::Zero();
  Eigen::Vector3d mean_translation = Eigen::Vector3d::Zero();
  for (std::size_t k : sample) {
    mean_rotation += poses[k].linear();
    mean_translation += poses[k].translation();
  }
  mean_rotation /= static_cast<double>(sample.size());
  mean_translation /= static_cast<double>(sample.size());
  Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  for (std::size_t k : sample) {
    const Eigen::Matrix3d centred = poses[k].linear() - mean_rotation;
    normal += centred.transpose() * centred;
    rhs -= centred.transpose() * (poses[k].translation() - mean_translation);
  }
  PivotEstimate e;
  e.tip_in_tool_mm = normal.ldlt().solve(rhs);
  e.pivot_in_reference_mm = mean_rotation * e.tip_in_tool_mm + mean_translation;
  return e;
}

Indices Consensus(const std::vector<double>& residuals, double threshold_mm) {
  Indices inliers;
  for (std::size_t k = 0; k < residuals.size(); ++k) {
    if (residuals[k] <= threshold_mm) inliers.push_back(k);
  }
  return inliers;
}

// RANSAC over minimal samples of 3 poses (6 unknowns, 9 equations), then least squares on the
// consensus set until it stops changing. The sampling stops early once a sample of 3 inliers has
// been drawn with probability 1 - 1e-6 at the best inlier fraction seen (Fischler & Bolles).
Indices RansacInliers(const std::vector<Rigid3>& poses, const PivotOptions& options) {
  const std::size_t n = poses.size();
  std::mt19937 random(options.ransac_seed);
  std::uniform_int_distribution<std::size_t> pick(0, n - 1);
  Indices best;
  double best_sum_sq = std::numeric_limits<double>::infinity();
  double needed_iterations = options.ransac_iterations;
  for (int iteration = 0; iteration < options.ransac_iterations && iteration < needed_iterations;
       ++iteration) {
    Indices sample{pick(random), pick(random), pick(random)};
    if (sample[0] == sample[1] || sample[0] == sample[2] || sample[1] == sample[2]) continue;
    const RotationSummary summary = SummarizeSubset(poses, sample);
    if (summary.smallest_singular_value / std::sqrt(3.0) < options.min_normalized_singular_value) {
      continue;  // three nearly equal rotations: the sample does not determine the tip
    }
    const PivotEstimate e = SolveMinimal(poses, sample);
    std::size_t count = 0;
    double sum_sq = 0;
    for (const Rigid3& pose : poses) {
      const double d = Residual(pose, e);
      if (d <= options.inlier_threshold_mm) {
        ++count;
        sum_sq += d * d;
      }
    }
    if (count > best.size() || (count == best.size() && sum_sq < best_sum_sq)) {
      best = Consensus(Residuals(poses, e), options.inlier_threshold_mm);
      best_sum_sq = sum_sq;
      const double all_inliers = std::pow(static_cast<double>(count) / static_cast<double>(n), 3);
      if (all_inliers >= 1) break;
      needed_iterations = std::log(1e-6) / std::log1p(-all_inliers);
    }
  }
  if (best.size() < 3) {
    throw RefusedInput("pivot RANSAC: no 3 poses agree on one pivot point within " +
                       Mm(options.inlier_threshold_mm) +
                       "; the tip was not held in one place (a sweep rather than a pivot?)");
  }
  for (int round = 0; round < 10; ++round) {
    Indices next =
        Consensus(Residuals(poses, SolveAlgebraic(poses, best)), options.inlier_threshold_mm);
    if (next == best || next.size() < 3) break;
    best = std::move(next);
  }
  return best;
}

// PLUS-like rejection, per pose: refit on the survivors, drop poses whose residual exceeds
// mean + k * stddev of the survivors' residuals, until none is dropped.
Indices SigmaRejectionInliers(const std::vector<Rigid3>& poses, const PivotOptions& options) {
  Indices inliers(poses.size());
  std::iota(inliers.begin(), inliers.end(), std::size_t{0});
  while (true) {
    const std::vector<double> residuals = Residuals(poses, SolveAlgebraic(poses, inliers));
    double mean = 0, mean_sq = 0;
    for (std::size_t k : inliers) {
      mean += residuals[k];
      mean_sq += residuals[k] * residuals[k];
    }
    mean /= static_cast<double>(inliers.size());
    const double variance =
        std::max(0.0, mean_sq / static_cast<double>(inliers.size()) - mean * mean);
    const double limit = mean + options.rejection_sigmas * std::sqrt(variance);
    Indices kept;
    for (std::size_t k : inliers) {
      if (residuals[k] <= limit) kept.push_back(k);
    }
    if (kept.size() == inliers.size()) return inliers;
    if (static_cast<int>(kept.size()) < options.min_usable_poses) {
      throw RefusedInput("pivot 3-sigma rejection: only " + std::to_string(kept.size()) +
                         " poses are left, fewer than the " +
                         std::to_string(options.min_usable_poses) + " needed");
    }
    inliers = std::move(kept);
  }
}

// The rotation content of a set of poses: enough tilt, and not about one axis only?
struct RotationCheck {
  double spread_deg = 0;
  double smallest_singular_value = 0;
  double normalized_smallest_singular_value = 0;
  double condition_number = 0;
};

RotationCheck MeasureRotations(const std::vector<Rigid3>& poses, const Indices& subset) {
  const RotationSummary summary = SummarizeSubset(poses, subset);
  RotationCheck check;
  check.spread_deg = SpreadDeg(poses, subset, summary.mean_rotation);
  check.smallest_singular_value = summary.smallest_singular_value;
  check.normalized_smallest_singular_value =
      summary.smallest_singular_value / std::sqrt(static_cast<double>(subset.size()));
  check.condition_number = summary.smallest_singular_value > 0
                               ? summary.largest_singular_value / summary.smallest_singular_value
                               : std::numeric_limits<double>::infinity();
  return check;
}

void RefuseWeakRotations(const RotationCheck& check, const PivotOptions& options,
                         const std::string& which) {
  if (check.spread_deg < options.min_rotation_spread_deg) {
    throw RefusedInput("pivot calibration: the " + which + " turned by at most " +
                       Deg(check.spread_deg) + " from their mean orientation, less than the " +
                       Deg(options.min_rotation_spread_deg) +
                       " needed; tilt the tool further around the pivot");
  }
  if (check.normalized_smallest_singular_value < options.min_normalized_singular_value) {
    throw RefusedInput("pivot calibration: the " + which +
                       " rotate about a single axis (normalised smallest singular value " +
                       FormatShortest(check.normalized_smallest_singular_value) + " < " +
                       FormatShortest(options.min_normalized_singular_value) +
                       "), so the tip is undetermined along it; tilt the tool in two directions "
                       "rather than spinning it");
  }
}

}  // namespace

std::string_view ToString(PivotMethod method) {
  switch (method) {
    case PivotMethod::kAlgebraic:
      return "algebraic";
    case PivotMethod::kSphereFit:
      return "sphere fit";
    case PivotMethod::kRansac:
      return "RANSAC";
    case PivotMethod::kSigmaRejection:
      return "sigma rejection";
  }
  return "unknown";
}

double RotationSpreadDeg(const std::vector<Eigen::Matrix3d>& rotations) {
  if (rotations.empty()) throw std::invalid_argument("RotationSpreadDeg: no rotations");
  const RotationSummary summary = SummarizeRotations(
      [&](std::size_t k) -> const Eigen::Matrix3d& { return rotations[k]; }, rotations.size());
  double spread = 0;
  for (const Eigen::Matrix3d& r : rotations) {
    spread = std::max(spread, RotationAngleBetween(r, summary.mean_rotation));
  }
  return DegreesFromRadians(spread);
}

PivotResult CalibratePivot(const std::vector<TimedPose>& stylus_to_reference,
                           const PivotOptions& options) {
  CheckOptions(options);
  PivotResult result;
  result.method = options.method;

  // Usable poses: OK ones. An OK pose that is not a rigid transform is bad data, not noise.
  const UsablePoses usable = SelectUsablePoses(stylus_to_reference, "pivot calibration");
  const std::vector<Rigid3>& poses = usable.poses;
  result.skipped_count = usable.skipped_count;
  result.pose_index = usable.input_index;
  result.usable_count = static_cast<int>(poses.size());
  if (result.usable_count < options.min_usable_poses) {
    throw RefusedInput("pivot calibration: " + std::to_string(result.usable_count) +
                       " usable (OK) poses of " + std::to_string(stylus_to_reference.size()) +
                       " (" + std::to_string(result.skipped_count) + " not OK), fewer than the " +
                       std::to_string(options.min_usable_poses) + " needed");
  }
  Indices all(poses.size());
  std::iota(all.begin(), all.end(), std::size_t{0});
  const RotationCheck all_rotations = MeasureRotations(poses, all);
  result.rotation_spread_deg = all_rotations.spread_deg;
  RefuseWeakRotations(all_rotations, options, "poses");

  // Stage 1: the estimate (and, for the robust methods, the inlier set) of the chosen method.
  Indices inliers = all;
  PivotEstimate estimate;
  switch (options.method) {
    case PivotMethod::kAlgebraic:
      estimate = SolveAlgebraic(poses, all);
      break;
    case PivotMethod::kSphereFit:
      estimate = SolveSphereFit(poses);
      break;
    case PivotMethod::kRansac:
      inliers = RansacInliers(poses, options);
      estimate = SolveAlgebraic(poses, inliers);
      break;
    case PivotMethod::kSigmaRejection:
      inliers = SigmaRejectionInliers(poses, options);
      estimate = SolveAlgebraic(poses, inliers);
      break;
  }

  // Stage 2: robust refinement over every usable pose; the inliers are then the poses within
  // the inlier threshold.
  if (options.refine) {
    estimate = RefinePivot(poses, estimate, options.refinement);
    result.refined = true;
  }
  result.residual_mm = Residuals(poses, estimate);
  if (options.refine || options.method == PivotMethod::kRansac) {
    inliers = Consensus(result.residual_mm, options.inlier_threshold_mm);
  }
  result.inlier.assign(poses.size(), false);
  for (std::size_t k : inliers) result.inlier[k] = true;
  result.inlier_count = static_cast<int>(inliers.size());
  result.tip_in_tool_mm = estimate.tip_in_tool_mm;
  result.pivot_in_reference_mm = estimate.pivot_in_reference_mm;

  if (result.inlier_count < options.min_usable_poses) {
    throw RefusedInput(
        "pivot calibration: only " + std::to_string(result.inlier_count) + " of " +
        std::to_string(result.usable_count) + " poses lie within " +
        Mm(options.inlier_threshold_mm) + " of one pivot point, fewer than the " +
        std::to_string(options.min_usable_poses) +
        " needed; the tip was not held in one place (a sweep rather than a pivot?) or the "
        "tracking is noisier than the threshold");
  }
  const RotationCheck inlier_rotations = MeasureRotations(poses, inliers);
  result.inlier_rotation_spread_deg = inlier_rotations.spread_deg;
  result.smallest_singular_value = inlier_rotations.smallest_singular_value;
  result.normalized_smallest_singular_value = inlier_rotations.normalized_smallest_singular_value;
  result.condition_number = inlier_rotations.condition_number;
  RefuseWeakRotations(inlier_rotations, options, "inlier poses");

  double sum_sq = 0;
  for (std::size_t k : inliers) sum_sq += result.residual_mm[k] * result.residual_mm[k];
  result.rms_mm = std::sqrt(sum_sq / static_cast<double>(inliers.size()));

  const double inlier_fraction =
      static_cast<double>(result.inlier_count) / static_cast<double>(result.usable_count);
  if (result.rms_mm > options.poor_rms_mm) {
    result.quality = PivotQuality::kPoor;
    result.quality_reason =
        "RMS residual " + Mm(result.rms_mm) + " exceeds the limit of " + Mm(options.poor_rms_mm);
  } else if (inlier_fraction < options.min_inlier_fraction) {
    result.quality = PivotQuality::kPoor;
    result.quality_reason = "only " + std::to_string(result.inlier_count) + " of " +
                            std::to_string(result.usable_count) + " poses are inliers (less than " +
                            FormatShortest(100 * options.min_inlier_fraction) + " %)";
  } else {
    result.quality = PivotQuality::kGood;
  }
  return result;
}

}  // namespace ostnav::calibration
