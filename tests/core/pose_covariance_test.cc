// First-order covariance propagation on SE(3), checked against closed forms and Monte Carlo.
//
// Monte Carlo: perturbations xi ~ N(0, Sigma) drawn with a fixed seed, applied on the left
// (T_true = Exp(xi) T), pushed through the operation, and read back as Log(T_result T^-1). The
// empirical covariance is compared entry by entry after normalising by the predicted standard
// deviations: |E_ij - P_ij| / sqrt(P_ii P_jj) < kMonteCarloTolerance. With N = 200,000 samples the
// sampling standard deviation of such an entry is at most sqrt(2 / N) = 0.0032. Measured: 0.006
// (composition), 0.0045 (inverse), 0.0105 (point), the last partly second order: the point is
// 1.5 m from the tracker, where 0.6 degree of rotation noise moves it along the line of sight by a
// second-order amount not negligible against the small first-order variance there. 0.02 leaves a
// margin for both; leaving out the adjoint is off by more than 1000.
#include "core/pose_covariance.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>

#include <cmath>
#include <random>

namespace ostnav {
namespace {

constexpr int kSamples = 200000;
constexpr double kMonteCarloTolerance = 0.02;

// A full (correlated) covariance with rotation std about `rot_std` rad and translation std about
// `trans_std` mm.
PoseCovariance RandomCovariance(std::mt19937& rng, double rot_std, double trans_std) {
  std::normal_distribution<double> normal;
  Eigen::Matrix<double, 6, 6> m;
  for (int i = 0; i < 36; ++i) m(i) = normal(rng);
  const PoseCovariance correlated = (m * m.transpose()) / 6.0 + PoseCovariance::Identity();
  Eigen::Matrix<double, 6, 1> scale;
  scale << rot_std, rot_std, rot_std, trans_std, trans_std, trans_std;
  const Eigen::Matrix<double, 6, 1> d =
      scale.cwiseProduct(correlated.diagonal().cwiseSqrt().cwiseInverse());
  return d.asDiagonal() * correlated * d.asDiagonal();
}

class GaussianSampler {
 public:
  GaussianSampler(const PoseCovariance& covariance, std::mt19937* rng)
      : lower_(covariance.llt().matrixL()), rng_(rng) {}
  PoseTangent operator()() {
    PoseTangent z;
    for (int i = 0; i < 6; ++i) z[i] = normal_(*rng_);
    return lower_ * z;
  }

 private:
  Eigen::Matrix<double, 6, 6> lower_;
  std::mt19937* rng_;
  std::normal_distribution<double> normal_;
};

template <int N>
double NormalisedError(const Eigen::Matrix<double, N, N>& empirical,
                       const Eigen::Matrix<double, N, N>& predicted) {
  double worst = 0;
  for (int i = 0; i < N; ++i) {
    for (int j = 0; j < N; ++j) {
      const double scale = std::sqrt(predicted(i, i) * predicted(j, j));
      worst = std::max(worst, std::abs(empirical(i, j) - predicted(i, j)) / scale);
    }
  }
  return worst;
}

// Covariance of zero-mean samples (the perturbations have mean zero to first order; the mean is
// still removed so a bias would not masquerade as variance).
template <int N>
class CovarianceAccumulator {
 public:
  void Add(const Eigen::Matrix<double, N, 1>& x) {
    sum_ += x;
    sum_outer_ += x * x.transpose();
    ++count_;
  }
  Eigen::Matrix<double, N, N> Covariance() const {
    const Eigen::Matrix<double, N, 1> mean = sum_ / count_;
    return (sum_outer_ - count_ * mean * mean.transpose()) / (count_ - 1);
  }

 private:
  Eigen::Matrix<double, N, 1> sum_ = Eigen::Matrix<double, N, 1>::Zero();
  Eigen::Matrix<double, N, N> sum_outer_ = Eigen::Matrix<double, N, N>::Zero();
  double count_ = 0;
};

const Rigid3 kStylusToTracker =
    FromRotationVector(Eigen::Vector3d(0.4, -1.1, 0.7), Eigen::Vector3d(120.0, -45.0, -1450.0));
const Rigid3 kTipToStylus =
    FromRotationVector(Eigen::Vector3d(0.05, 0.02, -0.3), Eigen::Vector3d(1.5, -2.0, 160.0));

TEST(Se3, ExpOfScrewMotionMatchesClosedForm) {
  // Rotation by a about z with unit velocity along x: t = (sin a / a, (1 - cos a) / a, 0).
  const double a = 0.8;
  PoseTangent xi;
  xi << 0, 0, a, 1, 0, 0;
  const Rigid3 t = Se3Exp(xi);
  EXPECT_NEAR((t.translation() - Eigen::Vector3d(std::sin(a) / a, (1 - std::cos(a)) / a, 0)).norm(),
              0, 1e-14);
  EXPECT_NEAR(RotationAngleBetween(t.linear(), Eigen::Matrix3d::Identity()), a, 1e-14);
  // Velocity along the rotation axis is unchanged.
  xi << 0, 0, a, 0, 0, 3;
  EXPECT_NEAR((Se3Exp(xi).translation() - Eigen::Vector3d(0, 0, 3)).norm(), 0, 1e-14);
}

TEST(Se3, LogInvertsExp) {
  std::mt19937 rng(7);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 100; ++trial) {
    PoseTangent xi;
    for (int i = 0; i < 6; ++i) xi[i] = normal(rng);
    xi.tail<3>() *= 100.0;
    if (xi.head<3>().norm() > 3.0) continue;  // stay below pi
    EXPECT_LT((Se3Log(Se3Exp(xi)) - xi).norm(), 1e-10) << xi.transpose();
  }
  PoseTangent tiny;
  tiny << 1e-9, -2e-9, 0, 1, 2, 3;
  EXPECT_LT((Se3Log(Se3Exp(tiny)) - tiny).norm(), 1e-15);
}

TEST(Adjoint, MovesAPerturbationAcrossATransform) {
  // T Exp(xi) T^-1 = Exp(Ad_T xi), exactly (not only to first order).
  std::mt19937 rng(11);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 20; ++trial) {
    PoseTangent xi;
    for (int i = 0; i < 6; ++i) xi[i] = 0.3 * normal(rng);
    const Rigid3 left = kStylusToTracker * Se3Exp(xi) * kStylusToTracker.inverse();
    const Rigid3 right = Se3Exp(Adjoint(kStylusToTracker) * xi);
    EXPECT_LT((left.matrix() - right.matrix()).cwiseAbs().maxCoeff(), 1e-9);
  }
  // Ad of an inverse is the inverse of Ad.
  EXPECT_LT(
      (Adjoint(kStylusToTracker.inverse()) * Adjoint(kStylusToTracker) - PoseAdjoint::Identity())
          .cwiseAbs()
          .maxCoeff(),
      1e-9);
}

TEST(PoseCovariance, CompositionMatchesMonteCarlo) {
  std::mt19937 rng(2024);
  const PoseCovariance a_cov = RandomCovariance(rng, 0.01, 0.3);
  const PoseCovariance b_cov = RandomCovariance(rng, 0.01, 0.3);
  // tip_to_tracker = stylus_to_tracker * tip_to_stylus.
  const Rigid3 tip_to_tracker = kStylusToTracker * kTipToStylus;
  const PoseCovariance predicted = ComposeCovariance(kStylusToTracker, a_cov, b_cov);

  GaussianSampler sample_a(a_cov, &rng), sample_b(b_cov, &rng);
  CovarianceAccumulator<6> accumulator;
  for (int i = 0; i < kSamples; ++i) {
    const Rigid3 perturbed =
        Se3Exp(sample_a()) * kStylusToTracker * Se3Exp(sample_b()) * kTipToStylus;
    accumulator.Add(Se3Log(perturbed * tip_to_tracker.inverse()));
  }
  const PoseCovariance empirical = accumulator.Covariance();
  EXPECT_LT(NormalisedError<6>(empirical, predicted), kMonteCarloTolerance);
  // The test can tell: ignoring the adjoint (adding the covariances) is far off.
  EXPECT_GT(NormalisedError<6>(empirical, PoseCovariance(a_cov + b_cov)),
            10 * kMonteCarloTolerance);
}

TEST(PoseCovariance, InverseMatchesMonteCarlo) {
  std::mt19937 rng(99);
  const PoseCovariance cov = RandomCovariance(rng, 0.01, 0.3);
  const PoseCovariance predicted = InverseCovariance(kStylusToTracker, cov);
  const Rigid3 tracker_to_stylus = kStylusToTracker.inverse();

  GaussianSampler sample(cov, &rng);
  CovarianceAccumulator<6> accumulator;
  for (int i = 0; i < kSamples; ++i) {
    const Rigid3 perturbed = (Se3Exp(sample()) * kStylusToTracker).inverse();
    accumulator.Add(Se3Log(perturbed * tracker_to_stylus.inverse()));
  }
  const PoseCovariance empirical = accumulator.Covariance();
  EXPECT_LT(NormalisedError<6>(empirical, predicted), kMonteCarloTolerance);
  EXPECT_GT(NormalisedError<6>(empirical, cov), 10 * kMonteCarloTolerance);
}

TEST(PoseCovariance, TransformedPointMatchesMonteCarlo) {
  std::mt19937 rng(5);
  const PoseCovariance cov = RandomCovariance(rng, 0.01, 0.3);
  const Eigen::Vector3d tip_in_stylus(1.5, -2.0, 160.0);
  Eigen::Matrix3d tip_cov;  // the tip's own uncertainty (pivot calibration), mm^2
  tip_cov << 0.04, 0.01, 0.0, 0.01, 0.09, -0.02, 0.0, -0.02, 0.25;
  const Eigen::Matrix3d predicted_exact =
      TransformedPointCovariance(kStylusToTracker, cov, tip_in_stylus);
  const Eigen::Matrix3d predicted =
      TransformedPointCovariance(kStylusToTracker, cov, tip_in_stylus, tip_cov);

  GaussianSampler sample(cov, &rng);
  const Eigen::Matrix3d tip_lower = tip_cov.llt().matrixL();
  std::normal_distribution<double> normal;
  CovarianceAccumulator<3> exact_accumulator, noisy_accumulator;
  const Eigen::Vector3d expected = kStylusToTracker * tip_in_stylus;
  for (int i = 0; i < kSamples; ++i) {
    const Rigid3 perturbed = Se3Exp(sample()) * kStylusToTracker;
    exact_accumulator.Add(perturbed * tip_in_stylus - expected);
    const Eigen::Vector3d tip_noise =
        tip_lower * Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
    noisy_accumulator.Add(perturbed * (tip_in_stylus + tip_noise) - expected);
  }
  EXPECT_LT(NormalisedError<3>(exact_accumulator.Covariance(), predicted_exact),
            kMonteCarloTolerance);
  EXPECT_LT(NormalisedError<3>(noisy_accumulator.Covariance(), predicted), kMonteCarloTolerance);
  // The 160 mm lever arm dominates: the translation block alone is far off.
  EXPECT_GT(NormalisedError<3>(exact_accumulator.Covariance(),
                               Eigen::Matrix3d(cov.bottomRightCorner<3, 3>())),
            10 * kMonteCarloTolerance);
}

TEST(PoseCovariance, CovarianceProblemNamesTheDefect) {
  PoseCovariance c = PoseCovariance::Identity();
  EXPECT_EQ(CovarianceProblem(c), "");
  c(0, 1) = 0.5;
  EXPECT_NE(CovarianceProblem(c).find("not symmetric"), std::string::npos);
  c = PoseCovariance::Identity();
  c(4, 4) = -1;
  EXPECT_NE(CovarianceProblem(c).find("negative variance at index 4"), std::string::npos);
  c(4, 4) = NAN;
  EXPECT_NE(CovarianceProblem(c).find("not finite"), std::string::npos);
}

}  // namespace
}  // namespace ostnav
