#include "registration/paired_point.h"

#include "core/refused_input.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

namespace ostnav::registration {
namespace {

std::string Mm(double value, int decimals = 2) {
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", decimals, value);
  return text;
}

// Two significant digits, for sizes that may be tiny ("2.3e-08").
std::string TwoDigits(double value) {
  char text[64];
  std::snprintf(text, sizeof text, "%.2g", value);
  return text;
}

// "point 3 of 6": counted from 1, as a technician reads a list.
std::string PointLabel(const char* set_name, std::size_t i, std::size_t n) {
  return std::string(set_name) + " point " + std::to_string(i + 1) + " of " + std::to_string(n);
}

// Weighted sums of the pairs, with every point taken relative to a fixed origin per set (the
// weighted centroids of the whole set). Removing one pair from these sums is then exact up to
// rounding of numbers of the size of the spread, which is how leave-one-out avoids N full solves.
struct PairMoments {
  double weight = 0;
  int positive_pairs = 0;  // pairs with weight > 0
  Eigen::Vector3d moving_sum = Eigen::Vector3d::Zero();
  Eigen::Vector3d fixed_sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d fixed_moving = Eigen::Matrix3d::Zero();   // sum w f m^T
  Eigen::Matrix3d moving_moving = Eigen::Matrix3d::Zero();  // sum w m m^T
  Eigen::Matrix3d fixed_fixed = Eigen::Matrix3d::Zero();    // sum w f f^T

  // sign +1 adds the pair, -1 removes it.
  void Accumulate(const Eigen::Vector3d& m, const Eigen::Vector3d& f, double w, int sign) {
    const double sw = sign * w;
    weight += sw;
    if (w > 0) positive_pairs += sign;
    moving_sum += sw * m;
    fixed_sum += sw * f;
    fixed_moving += sw * f * m.transpose();
    moving_moving += sw * m * m.transpose();
    fixed_fixed += sw * f * f.transpose();
  }

  Eigen::Vector3d MovingCentroid() const { return moving_sum / weight; }
  Eigen::Vector3d FixedCentroid() const { return fixed_sum / weight; }
  // Covariances about the weighted centroids, per unit weight.
  Eigen::Matrix3d MovingScatter() const {
    const Eigen::Vector3d c = MovingCentroid();
    return moving_moving / weight - c * c.transpose();
  }
  Eigen::Matrix3d FixedScatter() const {
    const Eigen::Vector3d c = FixedCentroid();
    return fixed_fixed / weight - c * c.transpose();
  }
  // H = sum w (f - c_f)(m - c_m)^T.
  Eigen::Matrix3d CrossCovariance() const {
    return fixed_moving - weight * FixedCentroid() * MovingCentroid().transpose();
  }
};

enum class Spread { kEnough, kCoincident, kCollinear };

// `coincident_below_mm`: see kCoincidentMm / kCoincidentRelative.
Spread ClassifySpread(const Eigen::Matrix3d& scatter, double coincident_below_mm) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(scatter, Eigen::EigenvaluesOnly);
  const Eigen::Vector3d lambda = eigen.eigenvalues();  // ascending
  const double rms_from_centroid = std::sqrt(std::max(0.0, lambda.sum()));
  if (!(rms_from_centroid >= coincident_below_mm)) return Spread::kCoincident;
  if (!(lambda[1] >= kCollinearEigenvalueRatio * lambda[2])) return Spread::kCollinear;
  return Spread::kEnough;
}

double CoincidentThresholdMm(const std::vector<Eigen::Vector3d>& points) {
  double largest = 0;
  for (const Eigen::Vector3d& p : points) largest = std::max(largest, p.cwiseAbs().maxCoeff());
  return std::max(kCoincidentMm, kCoincidentRelative * largest);
}

// Throws the refusal for a set that ClassifySpread found degenerate, with numbers a technician
// can check against the points: how far they are from the centroid, or from the best line.
[[noreturn]] void RefuseDegenerate(const char* set_name, Spread spread,
                                   const std::vector<Eigen::Vector3d>& points,
                                   const std::vector<double>& weights,
                                   const Eigen::Vector3d& centroid,
                                   const Eigen::Matrix3d& scatter) {
  if (spread == Spread::kCoincident) {
    double farthest = 0;
    for (std::size_t i = 0; i < points.size(); ++i) {
      if (weights[i] > 0) farthest = std::max(farthest, (points[i] - centroid).norm());
    }
    throw RefusedInput(std::string(set_name) + " points are coincident: all lie within " +
                       TwoDigits(farthest) + " mm of their centroid");
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(scatter);
  const Eigen::Vector3d direction = eigen.eigenvectors().col(2);
  double lowest = std::numeric_limits<double>::infinity(), highest = -lowest, across = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!(weights[i] > 0)) continue;
    const Eigen::Vector3d q = points[i] - centroid;
    const double along = q.dot(direction);
    lowest = std::min(lowest, along);
    highest = std::max(highest, along);
    across = std::max(across, (q - along * direction).norm());
  }
  throw RefusedInput(std::string(set_name) + " points are collinear: spread across the line " +
                     Mm(across) + " mm over a length of " + Mm(highest - lowest, 1) +
                     " mm (a registration needs at least 3 points that are not on one line)");
}

// The least-squares rotation and translation from the sums (Arun 1987 with the reflection fix):
// H = U S V^T, R = U diag(1, 1, det(U V^T)) V^T, t = c_fixed - R c_moving. The moments are
// relative to the origins `moving_origin` and `fixed_origin`.
Rigid3 SolveFromMoments(const PairMoments& sums, const Eigen::Vector3d& moving_origin,
                        const Eigen::Vector3d& fixed_origin) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(sums.CrossCovariance(),
                                              Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d& u = svd.matrixU();
  const Eigen::Matrix3d& v = svd.matrixV();
  // A negative determinant means the best orthogonal matrix is a reflection; flipping the axis
  // of the smallest singular value (JacobiSVD sorts them) gives the best proper rotation.
  Eigen::Vector3d d(1, 1, (u * v.transpose()).determinant() < 0 ? -1 : 1);
  Rigid3 moving_to_fixed = Rigid3::Identity();
  moving_to_fixed.linear() = u * d.asDiagonal() * v.transpose();
  moving_to_fixed.translation() =
      (fixed_origin + sums.FixedCentroid()) -
      moving_to_fixed.linear() * (moving_origin + sums.MovingCentroid());
  return moving_to_fixed;
}

void CheckFinite(const char* set_name, const std::vector<Eigen::Vector3d>& points) {
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) {
      throw RefusedInput(PointLabel(set_name, i, points.size()) +
                         " has a coordinate that is not a finite number");
    }
  }
}

// All ones when `weights` is empty; otherwise checked: one per pair, finite, >= 0, at least 3 > 0.
std::vector<double> CheckedWeights(const std::vector<double>& weights, std::size_t n) {
  if (weights.empty()) return std::vector<double>(n, 1.0);
  if (weights.size() != n) {
    throw RefusedInput("paired-point registration got " + std::to_string(weights.size()) +
                       " weights for " + std::to_string(n) + " pairs");
  }
  std::size_t positive = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(weights[i]) || weights[i] < 0) {
      throw RefusedInput("weight of pair " + std::to_string(i + 1) + " of " + std::to_string(n) +
                         " is " + FormatShortest(weights[i]) +
                         ": weights must be finite and not negative");
    }
    if (weights[i] > 0) ++positive;
  }
  if (positive == 0) throw RefusedInput("all weights are zero: no pair to register");
  if (positive < 3) {
    throw RefusedInput("only " + std::to_string(positive) +
                       " pairs have a positive weight; a registration needs at least 3");
  }
  return weights;
}

}  // namespace

PairedPointResult RegisterPairedPoints(const std::vector<Eigen::Vector3d>& moving,
                                       const std::vector<Eigen::Vector3d>& fixed,
                                       const std::vector<double>& weights) {
  return RegisterPairedPoints(moving, fixed, weights, PairedPointOptions{});
}

PairedPointResult RegisterPairedPoints(const std::vector<Eigen::Vector3d>& moving,
                                       const std::vector<Eigen::Vector3d>& fixed,
                                       const std::vector<double>& weights,
                                       const PairedPointOptions& options) {
  const std::size_t n = moving.size();
  if (fixed.size() != n) {
    throw RefusedInput("paired-point registration needs the same number of points in both sets: " +
                       std::to_string(n) + " moving, " + std::to_string(fixed.size()) + " fixed");
  }
  if (n < 3) {
    throw RefusedInput("paired-point registration needs at least 3 pairs, got " +
                       std::to_string(n));
  }
  CheckFinite("moving", moving);
  CheckFinite("fixed", fixed);
  const std::vector<double> w = CheckedWeights(weights, n);

  // First pass: the weighted centroids, the origins of all further sums.
  double total_weight = 0;
  Eigen::Vector3d moving_origin = Eigen::Vector3d::Zero(), fixed_origin = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    total_weight += w[i];
    moving_origin += w[i] * moving[i];
    fixed_origin += w[i] * fixed[i];
  }
  moving_origin /= total_weight;
  fixed_origin /= total_weight;

  PairMoments all;
  for (std::size_t i = 0; i < n; ++i) {
    all.Accumulate(moving[i] - moving_origin, fixed[i] - fixed_origin, w[i], +1);
  }

  const double moving_coincident_below_mm = CoincidentThresholdMm(moving);
  const double fixed_coincident_below_mm = CoincidentThresholdMm(fixed);
  const Eigen::Matrix3d moving_scatter = all.MovingScatter();
  const Eigen::Matrix3d fixed_scatter = all.FixedScatter();
  if (Spread s = ClassifySpread(moving_scatter, moving_coincident_below_mm); s != Spread::kEnough) {
    RefuseDegenerate("moving", s, moving, w, moving_origin, moving_scatter);
  }
  if (Spread s = ClassifySpread(fixed_scatter, fixed_coincident_below_mm); s != Spread::kEnough) {
    RefuseDegenerate("fixed", s, fixed, w, fixed_origin, fixed_scatter);
  }

  PairedPointResult result;
  result.moving_to_fixed = SolveFromMoments(all, moving_origin, fixed_origin);
  result.residuals_mm.resize(n);
  double sum_squares = 0;
  for (std::size_t i = 0; i < n; ++i) {
    result.residuals_mm[i] = (result.moving_to_fixed * moving[i] - fixed[i]).norm();
    sum_squares += result.residuals_mm[i] * result.residuals_mm[i];
  }
  result.fre_mm = std::sqrt(sum_squares / static_cast<double>(n));

  if (options.leave_one_out && n >= 4) {
    result.leave_one_out_mm.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d m = moving[i] - moving_origin, f = fixed[i] - fixed_origin;
      PairMoments others = all;
      others.Accumulate(m, f, w[i], -1);
      const bool degenerate =
          others.positive_pairs < 3 ||
          ClassifySpread(others.MovingScatter(), moving_coincident_below_mm) != Spread::kEnough ||
          ClassifySpread(others.FixedScatter(), fixed_coincident_below_mm) != Spread::kEnough;
      result.leave_one_out_mm[i] =
          degenerate
              ? std::numeric_limits<double>::infinity()
              : (SolveFromMoments(others, moving_origin, fixed_origin) * moving[i] - fixed[i])
                    .norm();
    }
  }
  return result;
}

double PredictTreRms(const std::vector<Eigen::Vector3d>& fixed_fiducials, double fle_rms_mm,
                     const Eigen::Vector3d& target) {
  const std::size_t n = fixed_fiducials.size();
  if (n < 3) {
    throw RefusedInput("TRE prediction needs at least 3 fiducials, got " + std::to_string(n));
  }
  CheckFinite("fiducial", fixed_fiducials);
  if (!std::isfinite(fle_rms_mm) || fle_rms_mm < 0) {
    throw RefusedInput("TRE prediction needs a finite FLE >= 0 mm, got " +
                       FormatShortest(fle_rms_mm));
  }
  if (!target.allFinite()) {
    throw RefusedInput("TRE prediction target has a coordinate that is not a finite number");
  }

  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : fixed_fiducials) centroid += p;
  centroid /= static_cast<double>(n);
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& p : fixed_fiducials)
    scatter += (p - centroid) * (p - centroid).transpose();
  scatter /= static_cast<double>(n);

  const std::vector<double> ones(n, 1.0);
  const double coincident_below_mm = CoincidentThresholdMm(fixed_fiducials);
  if (Spread s = ClassifySpread(scatter, coincident_below_mm); s != Spread::kEnough) {
    RefuseDegenerate("fiducial", s, fixed_fiducials, ones, centroid, scatter);
  }

  // Principal axis k through the centroid with unit direction e_k. The squared distance of a point
  // q (relative to the centroid) from it is |q|^2 - (q . e_k)^2; averaged over the fiducials that
  // is trace(scatter) - e_k^T scatter e_k = trace(scatter) - lambda_k.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(scatter);
  const Eigen::Vector3d r = target - centroid;
  double sum_ratios = 0;
  for (int k = 0; k < 3; ++k) {
    const double f_k_squared = scatter.trace() - eigen.eigenvalues()[k];
    const double along = r.dot(eigen.eigenvectors().col(k));
    const double d_k_squared = r.squaredNorm() - along * along;
    sum_ratios += d_k_squared / f_k_squared;
  }
  const double tre_squared =
      fle_rms_mm * fle_rms_mm / static_cast<double>(n) * (1.0 + sum_ratios / 3.0);
  return std::sqrt(tre_squared);
}

namespace {

void CheckFreArguments(const char* what, int n_fiducials, double error_mm) {
  if (n_fiducials <= 2) {
    throw RefusedInput(std::string(what) + " needs at least 3 fiducials, got " +
                       std::to_string(n_fiducials) +
                       " (FRE^2 = (1 - 2/N) FLE^2 has no meaning below 3)");
  }
  if (!std::isfinite(error_mm) || error_mm < 0) {
    throw RefusedInput(std::string(what) + " needs a finite error >= 0 mm, got " +
                       FormatShortest(error_mm));
  }
}

}  // namespace

double ExpectedFreRms(int n_fiducials, double fle_rms_mm) {
  CheckFreArguments("expected FRE", n_fiducials, fle_rms_mm);
  return fle_rms_mm * std::sqrt(1.0 - 2.0 / n_fiducials);
}

double EstimateFleFromFre(int n_fiducials, double fre_rms_mm) {
  CheckFreArguments("FLE estimate", n_fiducials, fre_rms_mm);
  return fre_rms_mm / std::sqrt(1.0 - 2.0 / n_fiducials);
}

}  // namespace ostnav::registration
