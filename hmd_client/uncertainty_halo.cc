#include "hmd_client/uncertainty_halo.h"

#include "core/pose_covariance.h"
#include "registration/paired_point.h"

#include <Eigen/Eigenvalues>

#include <cmath>
#include <limits>
#include <stdexcept>

namespace ostnav {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Gauss-Legendre nodes and weights on (-1, 1), computed once (Newton on the Legendre
// polynomial, Numerical Recipes' gauleg).
struct GaussLegendre {
  static constexpr int kNodes = 24;
  double node[kNodes];
  double weight[kNodes];
  double sin_half_pi_node[kNodes];  // sin and cos of t = node * pi / 2, used by every integral
  double cos_half_pi_node[kNodes];
  GaussLegendre() {
    for (int i = 0; i < kNodes; ++i) {
      double x = std::cos(kPi * (i + 0.75) / (kNodes + 0.5));
      double derivative = 1;
      for (int iteration = 0; iteration < 100; ++iteration) {
        double p0 = 1;
        double p1 = 0;
        for (int k = 1; k <= kNodes; ++k) {
          const double p2 = p1;
          p1 = p0;
          p0 = ((2 * k - 1) * x * p1 - (k - 1) * p2) / k;
        }
        derivative = kNodes * (x * p0 - p1) / (x * x - 1);
        const double step = p0 / derivative;
        x -= step;
        if (std::abs(step) < 1e-15) break;
      }
      node[i] = x;
      weight[i] = 2 / ((1 - x * x) * derivative * derivative);
      sin_half_pi_node[i] = std::sin(x * kPi / 2);
      cos_half_pi_node[i] = std::cos(x * kPi / 2);
    }
  }
};

const GaussLegendre& Quadrature() {
  static const GaussLegendre quadrature;
  return quadrature;
}

// P(|e| <= r) for e ~ N(0, diag(variances)), variances sorted largest first, by peeling off one
// axis at a time: with e_1 = sqrt(v_1) X and X = (r / sqrt(v_1)) sin(t), the rest must lie within
// r cos(t), so
//   P_k(r) = integral over t in (-pi/2, pi/2) of phi(X) P_{k-1}(r cos t) dX/dt dt,
//   P_1(r) = erf(r / sqrt(2 v)),   and 1 for a zero variance.
// The integrand is smooth on the interval (Gauss-Legendre converges fast), and a vanishing
// variance (a degenerate direction) needs no special care.
double ProbabilityInside(const double* variances, int count, double r) {
  if (count == 0 || variances[0] <= 0) return r >= 0 ? 1.0 : 0.0;
  if (count == 1) return std::erf(r / std::sqrt(2 * variances[0]));
  const GaussLegendre& quadrature = Quadrature();
  const double reach = r / std::sqrt(variances[0]);  // |X| up to this
  double sum = 0;
  for (int i = 0; i < GaussLegendre::kNodes; ++i) {
    const double x = reach * quadrature.sin_half_pi_node[i];
    const double cos_t = quadrature.cos_half_pi_node[i];
    const double density = std::exp(-0.5 * x * x) / std::sqrt(2 * kPi);
    sum += quadrature.weight[i] * density * reach * cos_t *
           ProbabilityInside(variances + 1, count - 1, r * cos_t);
  }
  return sum * kPi / 2;
}

// Bisection for the radius; the probability grows monotonically with it.
template <int N>
double SolveRadius(const Eigen::Matrix<double, N, N>& covariance, double probability) {
  if (!(probability > 0 && probability < 1)) {
    throw std::invalid_argument("RadiusContaining: probability must be in (0, 1)");
  }
  if (!covariance.allFinite()) return std::numeric_limits<double>::infinity();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, N, N>> eigen(
      0.5 * (covariance + covariance.transpose()));
  Eigen::Matrix<double, N, 1> variances = eigen.eigenvalues().reverse().cwiseMax(0.0);
  const double largest = variances(0);
  if (largest <= 0) return 0;
  // |e| >= |e_1| puts the radius above the 1-D quantile of the largest axis (1.96 sigma_max);
  // the sphere around the 95 % ellipsoid bounds it above (sqrt(chi2_N(0.95)) sigma_max). Widened
  // a little for probabilities other than 0.95.
  const double sigma = std::sqrt(largest);
  double low = 0;
  double high =
      (probability <= 0.95 ? std::sqrt(N == 2 ? kChiSquare95TwoDof : kChiSquare95ThreeDof) : 10.0) *
      sigma;
  if (probability >= 0.95) low = 1.959 * sigma;
  for (int i = 0; i < 32; ++i) {  // bracket / 2^32: far below 1e-6 sigma
    const double mid = 0.5 * (low + high);
    (ProbabilityInside(variances.data(), N, mid) < probability ? low : high) = mid;
  }
  return 0.5 * (low + high);
}

}  // namespace

UncertainLink LinkFrom(const TimedPose& pose) {
  return {pose.transform, pose.covariance};
}

UncertainLink InverseLink(const UncertainLink& link) {
  UncertainLink out;
  out.a_to_b = link.a_to_b.inverse();
  if (link.covariance) out.covariance = InverseCovariance(link.a_to_b, *link.covariance);
  return out;
}

UncertainPoint PropagatePoint(const UncertainPoint& start,
                              const std::vector<UncertainLink>& links) {
  UncertainPoint p = start;
  for (const UncertainLink& link : links) {
    const PoseCovariance covariance = link.covariance.value_or(PoseCovariance::Zero());
    p.complete = p.complete && link.covariance.has_value();
    p.covariance = TransformedPointCovariance(link.a_to_b, covariance, p.point, p.covariance);
    p.point = link.a_to_b * p.point;
  }
  return p;
}

Eigen::Matrix3d TreCovariance(double tre_rms_mm) {
  return Eigen::Matrix3d::Identity() * (tre_rms_mm * tre_rms_mm / 3.0);
}

Eigen::Matrix3d TreCovariance(const std::vector<Eigen::Vector3d>& fixed_fiducials,
                              double fle_rms_mm, const Eigen::Vector3d& target_in_fixed) {
  return TreCovariance(registration::PredictTreRms(fixed_fiducials, fle_rms_mm, target_in_fixed));
}

double RadiusContaining(const Eigen::Matrix3d& covariance, double probability) {
  return SolveRadius<3>(covariance, probability);
}

double RadiusContaining(const Eigen::Matrix2d& covariance, double probability) {
  return SolveRadius<2>(covariance, probability);
}

Eigen::Matrix<double, 2, 3> ProjectionJacobian(const SpaamMatrix& eye,
                                               const Eigen::Vector3d& point_in_hmd) {
  // u = (g1 . p) / (g3 . p): du/dp = (g1 - u g3) / w over the first three columns.
  const Eigen::Vector3d h = eye * point_in_hmd.homogeneous();
  const double u = h.x() / h.z();
  const double v = h.y() / h.z();
  Eigen::Matrix<double, 2, 3> j;
  j.row(0) = (eye.block<1, 3>(0, 0) - u * eye.block<1, 3>(2, 0)) / h.z();
  j.row(1) = (eye.block<1, 3>(1, 0) - v * eye.block<1, 3>(2, 0)) / h.z();
  return j;
}

Eigen::Matrix2d ScreenCovariance(const SpaamMatrix& eye, const Eigen::Vector3d& point_in_hmd,
                                 const Eigen::Matrix3d& covariance_in_hmd) {
  const Eigen::Matrix<double, 2, 3> j = ProjectionJacobian(eye, point_in_hmd);
  return j * covariance_in_hmd * j.transpose();
}

Halo ComputeHalo(const SpaamMatrix& eye, const UncertainPoint& point_in_hmd) {
  Halo halo;
  halo.complete = point_in_hmd.complete;
  halo.radius_95_mm = RadiusContaining(point_in_hmd.covariance, 0.95);
  const std::optional<SpaamProjection> projected = ProjectWithSpaam(eye, point_in_hmd.point);
  if (!projected || !projected->in_front) return halo;
  halo.on_screen = true;
  halo.centre_px = projected->pixel;
  halo.radius_95_px =
      RadiusContaining(ScreenCovariance(eye, point_in_hmd.point, point_in_hmd.covariance), 0.95);
  return halo;
}

}  // namespace ostnav
