// Rigid transforms and their conversions, checked against closed forms.
#include "core/rigid_transform.h"

#include <gtest/gtest.h>

#include <cmath>

namespace ostnav {
namespace {

constexpr double kPi = 3.14159265358979323846;

TEST(NdiPose, IdentityQuaternionIsIdentityRotation) {
  const Rigid3 t = FromNdi({1, 0, 0, 0, 10, 20, 30});
  EXPECT_TRUE(t.linear().isApprox(Eigen::Matrix3d::Identity(), 1e-15));
  EXPECT_EQ(t.translation(), Eigen::Vector3d(10, 20, 30));
}

TEST(NdiPose, OrderIsWFirst) {
  // 90 degrees about z: q = (cos 45, 0, 0, sin 45) in NDI's q0 qx qy qz order.
  const double c = std::cos(kPi / 4), s = std::sin(kPi / 4);
  const Rigid3 t = FromNdi({c, 0, 0, s, 0, 0, 0});
  // x axis goes to y.
  EXPECT_TRUE((t.linear() * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY(), 1e-12));
  const NdiPose back = ToNdi(t);
  EXPECT_NEAR(back[0], c, 1e-12);
  EXPECT_NEAR(back[3], s, 1e-12);
  EXPECT_NEAR(back[1], 0, 1e-12);
  EXPECT_NEAR(back[2], 0, 1e-12);
}

TEST(NdiPose, NegativeQuaternionIsSameRotationAndIsWrittenWithPositiveW) {
  const double c = std::cos(0.3), s = std::sin(0.3);
  const Rigid3 a = FromNdi({c, s, 0, 0, 1, 2, 3});
  const Rigid3 b = FromNdi({-c, -s, 0, 0, 1, 2, 3});
  EXPECT_TRUE(a.linear().isApprox(b.linear(), 1e-14));
  const NdiPose back = ToNdi(b);
  EXPECT_GT(back[0], 0);
  EXPECT_NEAR(back[1], s, 1e-14);
}

TEST(NdiPose, RotationMatchesClosedFormFromQuaternion) {
  // R(q) for q = (w, x, y, z) unit, the standard Hamilton form.
  const Eigen::Vector4d raw(0.7, -0.2, 0.5, 0.3);
  const Eigen::Vector4d q = raw.normalized();
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  Eigen::Matrix3d expected;
  expected << 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
      2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x), 2 * (x * z - w * y),
      2 * (y * z + w * x), 1 - 2 * (x * x + y * y);
  const Rigid3 t = FromNdi({w, x, y, z, 0, 0, 0});
  EXPECT_TRUE(t.linear().isApprox(expected, 1e-14));
}

TEST(NdiPose, RejectsNonUnitQuaternion) {
  try {
    FromNdi({0.9, 0, 0, 0, 0, 0, 0});
    FAIL() << "a quaternion of norm 0.9 was accepted";
  } catch (const GeometryError& e) {
    EXPECT_NE(std::string(e.what()).find("not unit"), std::string::npos) << e.what();
  }
  EXPECT_THROW(FromNdi({0, 0, 0, 0, 0, 0, 0}), GeometryError);
  EXPECT_THROW(FromNdi({1, 0, 0, 0, NAN, 0, 0}), GeometryError);
}

TEST(NdiPose, AcceptsFourDecimalRounding) {
  // NDI's TX replies: four decimals per quaternion component.
  const Rigid3 t = FromNdi({0.7071, 0, 0, 0.7071, 0, 0, 0});
  EXPECT_NEAR(t.linear().determinant(), 1.0, 1e-12);
}

TEST(Matrix, RowMajorOrderPutsTranslationInElements3_7_11) {
  const RowMajor16 v = {1, 0, 0, 10, 0, 1, 0, 20, 0, 0, 1, 30, 0, 0, 0, 1};
  const Rigid3 t = FromRowMajor(v);
  EXPECT_EQ(t.translation(), Eigen::Vector3d(10, 20, 30));
  EXPECT_EQ(ToRowMajor(t), v);
}

TEST(Matrix, RejectsNonOrthonormalRotation) {
  RowMajor16 v = {1, 0, 0, 0, 0, 1.01, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  try {
    FromRowMajor(v);
    FAIL() << "a scaled rotation was accepted";
  } catch (const GeometryError& e) {
    EXPECT_NE(std::string(e.what()).find("not orthonormal"), std::string::npos) << e.what();
  }
  // A reflection is orthonormal but not a rotation.
  v = {-1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  EXPECT_THROW(FromRowMajor(v), GeometryError);
  // A projective last row.
  v = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0.5, 1};
  EXPECT_THROW(FromRowMajor(v), GeometryError);
}

TEST(Matrix, SixDigitRotationsFromPlusFilesAreAccepted) {
  // The first frame of Prostate10_tracker.igs.mha.
  const Eigen::Matrix4d m = ParseRowMajor(
      "-0.208747 -0.972904 0.0993168 229.828 0.481211 -0.190655 -0.855521 -44.6484 0.851242 "
      "-0.130739 0.50794 -25.0031 0 0 0 1");
  const Rigid3 t = FromMatrix(m);
  EXPECT_NEAR(t.linear().determinant(), 1.0, 1e-12);
  EXPECT_NEAR(t.translation().x(), 229.828, 1e-12);
  // Projection onto the nearest rotation moves no element by more than the input's own error.
  EXPECT_LT((t.linear() - m.topLeftCorner<3, 3>()).cwiseAbs().maxCoeff(), 2.5e-4);
}

TEST(Matrix, TextRoundTripsExactly) {
  const Rigid3 t =
      FromRotationVector(Eigen::Vector3d(0.1, -0.7, 0.3), Eigen::Vector3d(60.6, -1e-7, 3));
  const std::string text = FormatRowMajor(t.matrix());
  EXPECT_EQ(ParseRowMajor(text), t.matrix());
  EXPECT_EQ(FormatShortest(60.6), "60.6");
  EXPECT_EQ(FormatShortest(-0.0), "0");
}

TEST(Matrix, ParseErrorsSayWhatIsWrong) {
  EXPECT_THROW(ParseRowMajor("1 0 0 0"), GeometryError);
  EXPECT_THROW(ParseRowMajor("1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1 7"), GeometryError);
  try {
    ParseRowMajor("1 0 0 0 0 1 0 0 0 0 x 0 0 0 0 1");
    FAIL();
  } catch (const GeometryError& e) {
    EXPECT_NE(std::string(e.what()).find("element 10"), std::string::npos) << e.what();
  }
  // PLUS sometimes writes -0 in the last row.
  EXPECT_NO_THROW(FromMatrix(ParseRowMajor("1 0 0 0 0 1 0 0 0 0 1 0 -0 0 -0 1")));
}

TEST(AxisAngle, QuarterTurnAboutXTakesYToZ) {
  const Rigid3 t = FromRotationVector(Eigen::Vector3d(kPi / 2, 0, 0));
  EXPECT_TRUE((t.linear() * Eigen::Vector3d::UnitY()).isApprox(Eigen::Vector3d::UnitZ(), 1e-12));
  EXPECT_TRUE(ToRotationVector(t.linear()).isApprox(Eigen::Vector3d(kPi / 2, 0, 0), 1e-12));
  EXPECT_NEAR(RotationAngleBetween(Eigen::Matrix3d::Identity(), t.linear()), kPi / 2, 1e-12);
}

TEST(AxisAngle, ZeroVectorIsIdentity) {
  EXPECT_TRUE(FromRotationVector(Eigen::Vector3d::Zero()).linear().isIdentity());
}

TEST(Composition, ReadsRightToLeft) {
  // stylus tip -> stylus -> tracker -> reference.
  const Rigid3 tip_to_stylus = FromRotationVector(Eigen::Vector3d::Zero(), {0, 0, -160});
  const Rigid3 stylus_to_tracker = FromRotationVector({0, kPi / 2, 0}, {100, 0, -1000});
  const Rigid3 reference_to_tracker = FromRotationVector({0, 0, 0}, {0, 50, -1000});
  const Rigid3 tip_to_reference =
      reference_to_tracker.inverse() * stylus_to_tracker * tip_to_stylus;
  // Tip at (0,0,-160) in stylus; rotated 90 deg about y: (-160, 0, 0); plus (100,0,-1000) in
  // tracker: (-60, 0, -1000); in reference: (-60, -50, 0).
  EXPECT_TRUE(
      (tip_to_reference * Eigen::Vector3d::Zero()).isApprox(Eigen::Vector3d(-60, -50, 0), 1e-12));
}

}  // namespace
}  // namespace ostnav
