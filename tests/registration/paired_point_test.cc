// Paired-point registration, FRE/TRE prediction and leave-one-out, checked against ground truth:
// exact recovery of known transforms, an independent solver (Horn 1987 quaternions), closed-form
// TRE cases and a seeded Monte Carlo of Fitzpatrick's FRE and TRE predictions.
#include "registration/paired_point.h"

#include "core/refused_input.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace ostnav::registration {
namespace {

using ::testing::HasSubstr;
using Points = std::vector<Eigen::Vector3d>;

Eigen::Matrix3d RandomRotation(std::mt19937& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  const Eigen::Quaterniond q(normal(rng), normal(rng), normal(rng), normal(rng));
  return q.normalized().toRotationMatrix();
}

Eigen::Vector3d RandomUnitVector(std::mt19937& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  return Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
}

Rigid3 RandomRigid(std::mt19937& rng) {
  std::uniform_real_distribution<double> offset(-200.0, 200.0);
  Rigid3 t = Rigid3::Identity();
  t.linear() = RandomRotation(rng);
  t.translation() = Eigen::Vector3d(offset(rng), offset(rng), offset(rng));
  return t;
}

Points RandomPoints(std::mt19937& rng, int n, double half_extent_mm = 100.0) {
  std::uniform_real_distribution<double> coordinate(-half_extent_mm, half_extent_mm);
  Points points(n);
  for (Eigen::Vector3d& p : points)
    p = Eigen::Vector3d(coordinate(rng), coordinate(rng), coordinate(rng));
  return points;
}

Points Transformed(const Rigid3& a_to_b, const Points& points_a) {
  Points points_b;
  for (const Eigen::Vector3d& p : points_a) points_b.push_back(a_to_b * p);
  return points_b;
}

void AddNoise(std::mt19937& rng, double sigma_per_axis_mm, Points& points) {
  std::normal_distribution<double> noise(0.0, sigma_per_axis_mm);
  for (Eigen::Vector3d& p : points) p += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
}

Eigen::Vector3d Centroid(const Points& points) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : points) c += p;
  return c / static_cast<double>(points.size());
}

// H = sum (f - c_f)(m - c_m)^T, the matrix whose SVD gives the rotation.
Eigen::Matrix3d CrossCovariance(const Points& moving, const Points& fixed) {
  const Eigen::Vector3d cm = Centroid(moving), cf = Centroid(fixed);
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < moving.size(); ++i) {
    h += (fixed[i] - cf) * (moving[i] - cm).transpose();
  }
  return h;
}

// Sum of squared residuals for a rotation with its best translation (centroid onto centroid).
double CostOfRotation(const Eigen::Matrix3d& r, const Points& moving, const Points& fixed) {
  const Eigen::Vector3d cm = Centroid(moving), cf = Centroid(fixed);
  double cost = 0;
  for (std::size_t i = 0; i < moving.size(); ++i) {
    cost += (r * (moving[i] - cm) - (fixed[i] - cf)).squaredNorm();
  }
  return cost;
}

// Horn 1987, an independent closed form: the best rotation is the unit quaternion of the largest
// eigenvalue of a symmetric 4x4 matrix built from S = sum (m - c_m)(f - c_f)^T. It is always a
// proper rotation, so it is the ground truth for the reflection case.
Eigen::Matrix3d HornRotation(const Points& moving, const Points& fixed) {
  const Eigen::Matrix3d s = CrossCovariance(moving, fixed).transpose();
  const double sxx = s(0, 0), sxy = s(0, 1), sxz = s(0, 2), syx = s(1, 0), syy = s(1, 1),
               syz = s(1, 2), szx = s(2, 0), szy = s(2, 1), szz = s(2, 2);
  Eigen::Matrix4d n;
  n << sxx + syy + szz, syz - szy, szx - sxz, sxy - syx,  //
      syz - szy, sxx - syy - szz, sxy + syx, szx + sxz,   //
      szx - sxz, sxy + syx, -sxx + syy - szz, syz + szy,  //
      sxy - syx, szx + sxz, syz + szy, -sxx - syy + szz;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eigen(n);
  const Eigen::Vector4d q = eigen.eigenvectors().col(3);
  return Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
}

double MaxAbsDifference(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return (a - b).cwiseAbs().maxCoeff();
}

// Runs `call`, which must throw RefusedInput, and returns its message.
template <typename Call>
std::string RefusalMessage(Call call) {
  try {
    call();
  } catch (const RefusedInput& e) {
    return e.what();
  }
  ADD_FAILURE() << "no RefusedInput was thrown";
  return "";
}

// ---- exact recovery ------------------------------------------------------------------------

TEST(RegisterPairedPoints, RecoversARandomRigidTransformExactly) {
  std::mt19937 rng(20261213);
  for (int n : {3, 4, 6, 50}) {
    for (int trial = 0; trial < 20; ++trial) {
      const Rigid3 moving_to_fixed = RandomRigid(rng);
      const Points moving = RandomPoints(rng, n);
      const Points fixed = Transformed(moving_to_fixed, moving);
      const PairedPointResult result = RegisterPairedPoints(moving, fixed);
      SCOPED_TRACE("n = " + std::to_string(n) + ", trial " + std::to_string(trial));
      EXPECT_LT(MaxAbsDifference(result.moving_to_fixed.linear(), moving_to_fixed.linear()), 1e-9);
      EXPECT_LT((result.moving_to_fixed.translation() - moving_to_fixed.translation()).norm(),
                1e-9);
      EXPECT_LT(result.fre_mm, 1e-9);
      ASSERT_EQ(result.residuals_mm.size(), static_cast<std::size_t>(n));
      for (double r : result.residuals_mm) EXPECT_LT(r, 1e-9);
      // With exact data every subset gives the same transform, so leave-one-out is 0 too.
      ASSERT_EQ(result.leave_one_out_mm.size(), n >= 4 ? static_cast<std::size_t>(n) : 0u);
      for (double d : result.leave_one_out_mm) EXPECT_LT(d, 1e-9);
    }
  }
}

TEST(RegisterPairedPoints, RecoversTheRotationOfExactlyPlanarPoints) {
  // Planar points give H a zero singular value; the sign of the third singular vectors is then
  // arbitrary and plain U V^T may be a reflection (Arun 1987 section VI). The answer must still
  // be the true rotation.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> coordinate(-60.0, 60.0);
  for (int trial = 0; trial < 50; ++trial) {
    Points moving;
    for (int i = 0; i < 5; ++i) moving.emplace_back(coordinate(rng), coordinate(rng), 0.0);
    const Rigid3 moving_to_fixed = RandomRigid(rng);
    const PairedPointResult result =
        RegisterPairedPoints(moving, Transformed(moving_to_fixed, moving));
    EXPECT_LT(MaxAbsDifference(result.moving_to_fixed.linear(), moving_to_fixed.linear()), 1e-9);
    EXPECT_LT((result.moving_to_fixed.translation() - moving_to_fixed.translation()).norm(), 1e-9);
  }
}

// ---- the reflection case --------------------------------------------------------------------

TEST(RegisterPairedPoints, NeverReturnsAReflectionAndStillFindsTheBestRotation) {
  // Nearly planar points (z within +-2 mm over 100 mm) whose partners are their mirror image
  // (x -> -x) with a little noise: the best orthogonal matrix is then a reflection, which plain
  // Arun (R = U V^T) returns.
  std::mt19937 rng(1987);
  std::uniform_real_distribution<double> coordinate(-50.0, 50.0), height(-2.0, 2.0);
  std::normal_distribution<double> small(0.0, 0.05);
  Points moving, fixed;
  for (int i = 0; i < 6; ++i) {
    const Eigen::Vector3d p(coordinate(rng), coordinate(rng), height(rng));
    moving.push_back(p);
    fixed.push_back(Eigen::Vector3d(-p.x(), p.y(), p.z()) + Eigen::Vector3d(10, -20, 30) +
                    Eigen::Vector3d(small(rng), small(rng), small(rng)));
  }
  // The premise: det(U V^T) < 0, so plain Arun gives a reflection, and it fits better than any
  // rotation can.
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(CrossCovariance(moving, fixed),
                                              Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d plain_arun = svd.matrixU() * svd.matrixV().transpose();
  ASSERT_LT(plain_arun.determinant(), 0);

  const PairedPointResult result = RegisterPairedPoints(moving, fixed);
  const Eigen::Matrix3d r = result.moving_to_fixed.linear();
  EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
  EXPECT_LT(MaxAbsDifference(r.transpose() * r, Eigen::Matrix3d::Identity()), 1e-12);
  EXPECT_LT(CostOfRotation(plain_arun, moving, fixed), CostOfRotation(r, moving, fixed));

  // The best rotation: equal to Horn's quaternion solution, and no nearby or far rotation does
  // better.
  EXPECT_LT(MaxAbsDifference(r, HornRotation(moving, fixed)), 1e-9);
  const double best = CostOfRotation(r, moving, fixed);
  std::uniform_real_distribution<double> log_angle(-5.0, 0.5);
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector3d axis = RandomUnitVector(rng);
    const double angle = std::pow(10.0, log_angle(rng));
    const Eigen::Matrix3d other = Eigen::AngleAxisd(angle, axis).toRotationMatrix() * r;
    EXPECT_GE(CostOfRotation(other, moving, fixed), best * (1 - 1e-12)) << "angle " << angle;
  }
  // The translation is the one that goes with the rotation: centroid onto centroid.
  EXPECT_LT((result.moving_to_fixed * Centroid(moving) - Centroid(fixed)).norm(), 1e-9);
}

TEST(RegisterPairedPoints, AgreesWithHornOnNoisyData) {
  std::mt19937 rng(42);
  for (int trial = 0; trial < 50; ++trial) {
    const Rigid3 moving_to_fixed = RandomRigid(rng);
    const Points moving = RandomPoints(rng, 8);
    Points fixed = Transformed(moving_to_fixed, moving);
    AddNoise(rng, 2.0, fixed);
    const PairedPointResult result = RegisterPairedPoints(moving, fixed);
    EXPECT_LT(MaxAbsDifference(result.moving_to_fixed.linear(), HornRotation(moving, fixed)), 1e-9);
  }
}

// ---- weights --------------------------------------------------------------------------------

TEST(RegisterPairedPoints, UnitWeightsGiveTheUnweightedAnswer) {
  std::mt19937 rng(3);
  const Points moving = RandomPoints(rng, 7);
  Points fixed = Transformed(RandomRigid(rng), moving);
  AddNoise(rng, 1.0, fixed);
  const PairedPointResult plain = RegisterPairedPoints(moving, fixed);
  for (double w : {1.0, 3.7}) {
    const PairedPointResult weighted =
        RegisterPairedPoints(moving, fixed, std::vector<double>(moving.size(), w));
    EXPECT_LT(MaxAbsDifference(weighted.moving_to_fixed.linear(), plain.moving_to_fixed.linear()),
              1e-12);
    EXPECT_LT((weighted.moving_to_fixed.translation() - plain.moving_to_fixed.translation()).norm(),
              1e-10);
    EXPECT_NEAR(weighted.fre_mm, plain.fre_mm, 1e-12);
  }
}

TEST(RegisterPairedPoints, IntegerWeightsEqualRepeatedPairs) {
  std::mt19937 rng(4);
  const Points moving = RandomPoints(rng, 5);
  Points fixed = Transformed(RandomRigid(rng), moving);
  AddNoise(rng, 1.0, fixed);
  const std::vector<double> weights = {2, 1, 3, 1, 1};
  Points moving_repeated, fixed_repeated;
  for (std::size_t i = 0; i < moving.size(); ++i) {
    for (int k = 0; k < static_cast<int>(weights[i]); ++k) {
      moving_repeated.push_back(moving[i]);
      fixed_repeated.push_back(fixed[i]);
    }
  }
  const Rigid3 weighted = RegisterPairedPoints(moving, fixed, weights).moving_to_fixed;
  const Rigid3 repeated = RegisterPairedPoints(moving_repeated, fixed_repeated).moving_to_fixed;
  EXPECT_LT(MaxAbsDifference(weighted.linear(), repeated.linear()), 1e-12);
  EXPECT_LT((weighted.translation() - repeated.translation()).norm(), 1e-10);
}

TEST(RegisterPairedPoints, ADownWeightedCorruptedPairBarelyMovesTheResult) {
  std::mt19937 rng(5);
  const Rigid3 moving_to_fixed = RandomRigid(rng);
  const Points moving = RandomPoints(rng, 6);
  Points fixed = Transformed(moving_to_fixed, moving);
  AddNoise(rng, 0.2, fixed);
  fixed[2] += Eigen::Vector3d(20, -15, 10);  // a pair that is simply wrong

  // The limit of a zero weight is the registration without that pair.
  Points moving_clean = moving, fixed_clean = fixed;
  moving_clean.erase(moving_clean.begin() + 2);
  fixed_clean.erase(fixed_clean.begin() + 2);
  const Rigid3 clean = RegisterPairedPoints(moving_clean, fixed_clean).moving_to_fixed;

  auto max_shift_at_points = [&](const Rigid3& a, const Rigid3& b) {
    double shift = 0;
    for (const Eigen::Vector3d& p : moving) shift = std::max(shift, (a * p - b * p).norm());
    return shift;
  };
  const Rigid3 equal = RegisterPairedPoints(moving, fixed).moving_to_fixed;
  const Rigid3 down = RegisterPairedPoints(moving, fixed, {1, 1, 1e-6, 1, 1, 1}).moving_to_fixed;
  const Rigid3 zero = RegisterPairedPoints(moving, fixed, {1, 1, 0, 1, 1, 1}).moving_to_fixed;
  EXPECT_GT(max_shift_at_points(equal, clean), 1.0);  // the corruption matters at equal weight
  EXPECT_LT(max_shift_at_points(down, clean), 1e-4);  // ~ weight * 27 mm
  EXPECT_LT(max_shift_at_points(zero, clean), 1e-9);
}

// ---- refusals -------------------------------------------------------------------------------

TEST(RegisterPairedPoints, RefusesTooFewPairsAndSizeMismatch) {
  const Points two = {{0, 0, 0}, {10, 0, 0}};
  EXPECT_THAT(RefusalMessage([&] { RegisterPairedPoints(two, two); }),
              HasSubstr("at least 3 pairs, got 2"));
  const Points four = {{0, 0, 0}, {10, 0, 0}, {0, 10, 0}, {0, 0, 10}};
  const Points five = {{0, 0, 0}, {10, 0, 0}, {0, 10, 0}, {0, 0, 10}, {5, 5, 5}};
  EXPECT_THAT(RefusalMessage([&] { RegisterPairedPoints(four, five); }),
              HasSubstr("4 moving, 5 fixed"));
}

TEST(RegisterPairedPoints, RefusesCollinearPointsNamingTheSetAndTheSpread) {
  const Points triangle = {{0, 0, 0}, {80, 0, 0}, {0, 60, 0}, {30, 20, 40}};
  const Points line = {{0, 0, 0}, {80, 0, 0}, {20, 0, 0}, {55, 0, 0}};
  const std::string fixed_message = RefusalMessage([&] { RegisterPairedPoints(triangle, line); });
  EXPECT_THAT(
      fixed_message,
      HasSubstr("fixed points are collinear: spread across the line 0.00 mm over a length of "
                "80.0 mm"));
  EXPECT_THAT(RefusalMessage([&] { RegisterPairedPoints(line, triangle); }),
              HasSubstr("moving points are collinear"));

  // Collinear up to 1e-9 mm of noise is still collinear.
  std::mt19937 rng(9);
  Points noisy_line = line;
  AddNoise(rng, 1e-9, noisy_line);
  EXPECT_THAT(RefusalMessage([&] { RegisterPairedPoints(triangle, noisy_line); }),
              HasSubstr("fixed points are collinear: spread across the line 0.00 mm"));
}

TEST(RegisterPairedPoints, CollinearityThresholdIsTheStatedEigenvalueRatio) {
  // Four points at x = +-40 mm, y = +-s: scatter eigenvalues 1600 and s^2 (mm^2), so the ratio
  // crosses kCollinearEigenvalueRatio = 1e-4 at s = 0.4 mm.
  auto rectangle = [](double s) {
    return Points{{-40, -s, 0}, {-40, s, 0}, {40, -s, 0}, {40, s, 0}};
  };
  const Points moving = rectangle(0.5);  // ratio 1.6e-4: accepted
  EXPECT_NO_THROW(RegisterPairedPoints(moving, moving));
  const Points thin = rectangle(0.3);  // ratio 5.6e-5: refused
  EXPECT_THAT(RefusalMessage([&] { RegisterPairedPoints(thin, thin); }),
              HasSubstr("spread across the line 0.30 mm over a length of 80.0 mm"));
}

TEST(RegisterPairedPoints, RefusesCoincidentPoints) {
  std::mt19937 rng(11);
  Points blob(5, Eigen::Vector3d(10, 20, 30));
  AddNoise(rng, 1e-8, blob);
  const Points spread = {{0, 0, 0}, {80, 0, 0}, {0, 60, 0}, {30, 20, 40}, {10, 10, 10}};
  EXPECT_THAT(RefusalMessage([&] { RegisterPairedPoints(spread, blob); }),
              HasSubstr("fixed points are coincident: all lie within "));
  // Far from the origin the threshold grows with the coordinates (rounding of 1e5 mm is 1e-11
  // mm, but the centroid's cancellation makes a 1e-5 mm spread meaningless there).
  Points far_blob(5, Eigen::Vector3d(1e5, -1e5, 1e5));
  AddNoise(rng, 1e-5, far_blob);
  EXPECT_THAT(RefusalMessage([&] { RegisterPairedPoints(far_blob, spread); }),
              HasSubstr("moving points are coincident: all lie within "));
}

TEST(RegisterPairedPoints, RefusesNonFiniteCoordinates) {
  Points good = {{0, 0, 0}, {80, 0, 0}, {0, 60, 0}, {30, 20, 40}};
  Points bad = good;
  bad[1].y() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(RefusalMessage([&] { RegisterPairedPoints(bad, good); }),
              HasSubstr("moving point 2 of 4 has a coordinate that is not a finite number"));
  bad = good;
  bad[3].z() = std::numeric_limits<double>::infinity();
  EXPECT_THAT(RefusalMessage([&] { RegisterPairedPoints(good, bad); }),
              HasSubstr("fixed point 4 of 4 has a coordinate that is not a finite number"));
}

TEST(RegisterPairedPoints, RefusesBadWeights) {
  const Points p = {{0, 0, 0}, {80, 0, 0}, {0, 60, 0}, {30, 20, 40}};
  EXPECT_THAT(RefusalMessage([&] {
                RegisterPairedPoints(p, p, {1, 1, -1, 1});
              }),
              HasSubstr("weight of pair 3 of 4 is -1"));
  EXPECT_THAT(RefusalMessage([&] {
                RegisterPairedPoints(p, p, {1, std::numeric_limits<double>::quiet_NaN(), 1, 1});
              }),
              HasSubstr("weight of pair 2 of 4 is nan"));
  EXPECT_THAT(RefusalMessage([&] {
                RegisterPairedPoints(p, p, {0, 0, 0, 0});
              }),
              HasSubstr("all weights are zero"));
  EXPECT_THAT(RefusalMessage([&] {
                RegisterPairedPoints(p, p, {1, 0, 0, 1});
              }),
              HasSubstr("only 2 pairs have a positive weight"));
  EXPECT_THAT(RefusalMessage([&] {
                RegisterPairedPoints(p, p, {1, 1, 1});
              }),
              HasSubstr("3 weights for 4 pairs"));
}

TEST(RegisterPairedPoints, ZeroWeightPointsDoNotCountTowardsTheSpread) {
  // Three collinear points carry the weight; the one off the line has weight 0.
  const Points p = {{0, 0, 0}, {40, 0, 0}, {80, 0, 0}, {30, 50, 0}};
  EXPECT_THAT(RefusalMessage([&] {
                RegisterPairedPoints(p, p, {1, 1, 1, 0});
              }),
              HasSubstr("moving points are collinear"));
}

// ---- leave-one-out --------------------------------------------------------------------------

// Six skull-screw-like fiducials over about 120 mm (head frame, mm).
const Points kSkullFiducials = {{60, 0, 20},  {-55, 10, 25}, {0, 70, 15},
                                {5, -65, 30}, {30, 35, 70},  {-30, -30, 65}};

TEST(LeaveOneOut, FlagsAFiducialDisplacedBy5mm) {
  // One of six skull fiducials is located 5 mm off (FLE 0.25 mm on all), each fiducial in turn
  // and in 20 directions. Its leave-one-out distance measures the displacement itself: the five
  // good fiducials predict where it belongs to within about 0.3 mm (their TRE and its FLE).
  // The good fiducials do NOT stay below 2 mm: each fit that leaves one of them out includes the
  // displaced fiducial, which pulls it by about 5 mm / 5 in translation plus a rotation (median
  // 2.4 mm, up to 3.9 mm over 1,800 such cases), so the test asserts that they stay below the
  // displaced one.
  std::mt19937 rng(2024);
  const Points& fixed = kSkullFiducials;
  for (std::size_t bad = 0; bad < fixed.size(); ++bad) {
    for (int direction_trial = 0; direction_trial < 20; ++direction_trial) {
      const Rigid3 moving_to_fixed = RandomRigid(rng);
      Points moving = Transformed(moving_to_fixed.inverse(), fixed);
      AddNoise(rng, 0.25 / std::sqrt(3.0), moving);
      moving[bad] += 5.0 * RandomUnitVector(rng);
      const PairedPointResult result = RegisterPairedPoints(moving, fixed);
      SCOPED_TRACE("displaced fiducial " + std::to_string(bad + 1) + ", direction " +
                   std::to_string(direction_trial));
      ASSERT_EQ(result.leave_one_out_mm.size(), fixed.size());
      EXPECT_GT(result.leave_one_out_mm[bad], 3.0);
      EXPECT_NEAR(result.leave_one_out_mm[bad], 5.0, 1.0);
      for (std::size_t i = 0; i < fixed.size(); ++i) {
        if (i == bad) continue;
        EXPECT_LT(result.leave_one_out_mm[i], result.leave_one_out_mm[bad]) << "fiducial " << i + 1;
      }
    }
  }
}

TEST(LeaveOneOut, MatchesAFullRegistrationWithoutThePoint) {
  std::mt19937 rng(31);
  const Points moving = RandomPoints(rng, 7);
  Points fixed = Transformed(RandomRigid(rng), moving);
  AddNoise(rng, 1.0, fixed);
  const std::vector<double> weights = {1, 2, 0.5, 1, 3, 1, 0.25};
  const PairedPointResult result = RegisterPairedPoints(moving, fixed, weights);
  for (std::size_t i = 0; i < moving.size(); ++i) {
    Points m = moving, f = fixed;
    std::vector<double> w = weights;
    m.erase(m.begin() + i);
    f.erase(f.begin() + i);
    w.erase(w.begin() + i);
    const Rigid3 without = RegisterPairedPoints(m, f, w).moving_to_fixed;
    EXPECT_NEAR(result.leave_one_out_mm[i], (without * moving[i] - fixed[i]).norm(), 1e-9);
  }
}

TEST(LeaveOneOut, IsInfiniteForAnEssentialFiducialAndCanBeTurnedOff) {
  // Without the fourth point the other three are collinear.
  const Points p = {{0, 0, 0}, {40, 0, 0}, {80, 0, 0}, {30, 50, 0}};
  const PairedPointResult result = RegisterPairedPoints(p, p);
  ASSERT_EQ(result.leave_one_out_mm.size(), 4u);
  EXPECT_EQ(result.leave_one_out_mm[3], std::numeric_limits<double>::infinity());
  for (int i = 0; i < 3; ++i) EXPECT_LT(result.leave_one_out_mm[i], 1e-9);

  const PairedPointResult off = RegisterPairedPoints(p, p, {}, {.leave_one_out = false});
  EXPECT_TRUE(off.leave_one_out_mm.empty());
  EXPECT_EQ(off.residuals_mm.size(), 4u);
}

// ---- TRE and FRE prediction -----------------------------------------------------------------

TEST(PredictTreRms, SquareOfFiducialsScikitSurgeryCase) {
  // Fiducials at (+-1, +-1, 0), FLE^2 = 1: principal axes x, y, z with f_x = f_y = 1, f_z = sqrt 2.
  // TRE^2 = 1/4 (1 + 1/3 (d_x^2 + d_y^2 + d_z^2 / 2)): 0.25 at the centroid, 0.75 at (2, 0, 0).
  const Points square = {{1, 1, 0}, {-1, 1, 0}, {-1, -1, 0}, {1, -1, 0}};
  EXPECT_NEAR(std::pow(PredictTreRms(square, 1.0, {0, 0, 0}), 2), 0.25, 1e-12);
  EXPECT_NEAR(std::pow(PredictTreRms(square, 1.0, {2, 0, 0}), 2), 0.75, 1e-12);
  // The prediction does not depend on where the configuration sits.
  std::mt19937 rng(46);
  const Rigid3 move = RandomRigid(rng);
  EXPECT_NEAR(
      std::pow(PredictTreRms(Transformed(move, square), 1.0, move * Eigen::Vector3d(2, 0, 0)), 2),
      0.75, 1e-9);
}

TEST(PredictTreRms, RectangleTargetOnThePrincipalAxis) {
  // Fiducials at (+-a, +-b, 0): f_x = b, f_y = a, f_z = sqrt(a^2 + b^2). A target at height h on
  // the z axis is h from the x and y axes and on the z axis:
  //   TRE^2 = FLE^2 / 4 (1 + (h^2 / b^2 + h^2 / a^2) / 3).
  const double a = 40, b = 20, h = 100, fle = 0.5;
  const Points rectangle = {{a, b, 0}, {-a, b, 0}, {-a, -b, 0}, {a, -b, 0}};
  const double expected = std::sqrt(fle * fle / 4 * (1 + (h * h / (b * b) + h * h / (a * a)) / 3));
  EXPECT_NEAR(PredictTreRms(rectangle, fle, {0, 0, h}), expected, 1e-12);
}

TEST(PredictTreRms, CubeOfFiducials) {
  // The 8 vertices of a cube of half-side s have isotropic scatter: f_k^2 = 2 s^2 about any axis
  // and TRE^2 = FLE^2 / 8 (1 + |r|^2 / (3 s^2)) for any target r from the centre.
  const double s = 50, fle = 0.3;
  Points cube;
  for (int i = 0; i < 8; ++i) cube.emplace_back(i & 1 ? s : -s, i & 2 ? s : -s, i & 4 ? s : -s);
  const Eigen::Vector3d centre(0, 0, 0);
  const Eigen::Vector3d target = Eigen::Vector3d(0.3, -0.5, 0.8).normalized() * 120;
  EXPECT_NEAR(PredictTreRms(cube, fle, centre), fle / std::sqrt(8.0), 1e-12);
  EXPECT_NEAR(PredictTreRms(cube, fle, target),
              std::sqrt(fle * fle / 8 * (1 + 120.0 * 120.0 / (3 * s * s))), 1e-12);
}

TEST(PredictTreRms, RefusesDegenerateConfigurations) {
  EXPECT_THAT(RefusalMessage([] {
                PredictTreRms({{0, 0, 0}, {1, 0, 0}}, 0.5, {0, 0, 0});
              }),
              HasSubstr("at least 3 fiducials, got 2"));
  EXPECT_THAT(RefusalMessage([] {
                PredictTreRms({{0, 0, 0}, {40, 0, 0}, {80, 0, 0}}, 0.5, {0, 0, 0});
              }),
              HasSubstr("fiducial points are collinear"));
  const Points square = {{1, 1, 0}, {-1, 1, 0}, {-1, -1, 0}, {1, -1, 0}};
  EXPECT_THAT(RefusalMessage([&] {
                PredictTreRms(square, -0.5, {0, 0, 0});
              }),
              HasSubstr("finite FLE >= 0 mm, got -0.5"));
  EXPECT_THAT(RefusalMessage([&] {
                PredictTreRms(square, 0.5, {0, std::numeric_limits<double>::quiet_NaN(), 0});
              }),
              HasSubstr("target has a coordinate that is not a finite number"));
}

TEST(ExpectedFre, FitzpatrickEquation10AndItsInverse) {
  EXPECT_NEAR(ExpectedFreRms(6, 0.5), 0.5 * std::sqrt(2.0 / 3.0), 1e-15);
  EXPECT_NEAR(ExpectedFreRms(3, 1.0), std::sqrt(1.0 / 3.0), 1e-15);
  EXPECT_NEAR(EstimateFleFromFre(6, ExpectedFreRms(6, 0.5)), 0.5, 1e-15);
  EXPECT_THAT(RefusalMessage([] { ExpectedFreRms(2, 0.5); }),
              HasSubstr("at least 3 fiducials, got 2"));
  EXPECT_THAT(RefusalMessage([] { EstimateFleFromFre(1, 0.5); }),
              HasSubstr("at least 3 fiducials, got 1"));
  EXPECT_THAT(RefusalMessage([] { ExpectedFreRms(6, -1); }), HasSubstr("got -1"));
}

// ---- Monte Carlo of Fitzpatrick's predictions -----------------------------------------------

TEST(MonteCarlo, EmpiricalFreAndTreAgreeWithPredictionsWithin10Percent) {
  // Six skull-screw fiducials, isotropic Gaussian FLE of 0.5 mm RMS (sigma = FLE / sqrt 3 per
  // axis) on the located (moving) fiducials, 1,000 seeded trials. Targets at the centroid, 50 mm
  // below it (deep in the head) and 150 mm away in two directions.
  const double fle_rms_mm = 0.5;
  const int trials = 1000;
  const Points& fixed = kSkullFiducials;
  const Eigen::Vector3d centroid = Centroid(fixed);
  const Points targets = {centroid, centroid + Eigen::Vector3d(0, 0, -50),
                          centroid + Eigen::Vector3d(1, 1, -1).normalized() * 150,
                          centroid + Eigen::Vector3d(150, 0, 0)};

  std::mt19937 rng(19981104);
  double fre_squares = 0;
  std::vector<double> tre_squares(targets.size(), 0.0);
  for (int trial = 0; trial < trials; ++trial) {
    const Rigid3 true_moving_to_fixed = RandomRigid(rng);
    Points moving = Transformed(true_moving_to_fixed.inverse(), fixed);
    AddNoise(rng, fle_rms_mm / std::sqrt(3.0), moving);
    const PairedPointResult result =
        RegisterPairedPoints(moving, fixed, {}, {.leave_one_out = false});
    fre_squares += result.fre_mm * result.fre_mm;
    for (std::size_t k = 0; k < targets.size(); ++k) {
      const Eigen::Vector3d target_in_moving = true_moving_to_fixed.inverse() * targets[k];
      tre_squares[k] += (result.moving_to_fixed * target_in_moving - targets[k]).squaredNorm();
    }
  }

  const double fre_rms = std::sqrt(fre_squares / trials);
  const double fre_expected = ExpectedFreRms(static_cast<int>(fixed.size()), fle_rms_mm);
  RecordProperty("fre_empirical_over_expected", std::to_string(fre_rms / fre_expected));
  EXPECT_NEAR(fre_rms / fre_expected, 1.0, 0.10)
      << "empirical " << fre_rms << " mm, expected " << fre_expected << " mm";
  for (std::size_t k = 0; k < targets.size(); ++k) {
    const double tre_rms = std::sqrt(tre_squares[k] / trials);
    const double tre_predicted = PredictTreRms(fixed, fle_rms_mm, targets[k]);
    RecordProperty("tre_empirical_over_predicted_" + std::to_string(k),
                   std::to_string(tre_rms / tre_predicted) + " (predicted " +
                       std::to_string(tre_predicted) + " mm)");
    EXPECT_NEAR(tre_rms / tre_predicted, 1.0, 0.10) << "target " << k << ": empirical " << tre_rms
                                                    << " mm, predicted " << tre_predicted << " mm";
  }
}

TEST(MonteCarlo, LeaveOneOutOfGoodFiducialsIsTheirFleAndTheTreOfTheOthers) {
  // With no bad fiducial, leave-one-out distance i is the localisation error of fiducial i plus
  // the registration error of the other five at its position; the two are independent, so
  //   E[LOO_i^2] = FLE^2 + TRE_others(f_i)^2.
  const double fle_rms_mm = 0.5;
  const int trials = 1000;
  const Points& fixed = kSkullFiducials;
  std::mt19937 rng(20011);
  std::vector<double> loo_squares(fixed.size(), 0.0);
  for (int trial = 0; trial < trials; ++trial) {
    const Rigid3 true_moving_to_fixed = RandomRigid(rng);
    Points moving = Transformed(true_moving_to_fixed.inverse(), fixed);
    AddNoise(rng, fle_rms_mm / std::sqrt(3.0), moving);
    const PairedPointResult result = RegisterPairedPoints(moving, fixed);
    for (std::size_t i = 0; i < fixed.size(); ++i) {
      loo_squares[i] += result.leave_one_out_mm[i] * result.leave_one_out_mm[i];
    }
  }
  for (std::size_t i = 0; i < fixed.size(); ++i) {
    Points others = fixed;
    others.erase(others.begin() + i);
    const double tre = PredictTreRms(others, fle_rms_mm, fixed[i]);
    const double predicted = std::sqrt(fle_rms_mm * fle_rms_mm + tre * tre);
    const double empirical = std::sqrt(loo_squares[i] / trials);
    RecordProperty("loo_empirical_over_predicted_" + std::to_string(i + 1),
                   std::to_string(empirical / predicted));
    EXPECT_NEAR(empirical / predicted, 1.0, 0.10)
        << "fiducial " << i + 1 << ": empirical " << empirical << " mm, predicted " << predicted
        << " mm";
  }
}

}  // namespace
}  // namespace ostnav::registration
