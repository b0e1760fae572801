// The uncertainty halo on the display: each eye draws the circle that holds the true point's
// projection with 95 % probability (hmd_client/uncertainty_halo.h, J C J^T through that eye).
// A circle fitted to the ring's pixels in the PNG has the radius the eye's own projection gives
// (computed here from the eye camera, independently of the renderer's GL matrices) within 1 px.

#include "hmd_client/stereo_renderer.h"
#include "hmd_client/uncertainty_halo.h"
#include "tests/hmd_client/render_test_support.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <iostream>

namespace ostnav::hmd {
namespace {

constexpr int kWidth = 480;
constexpr int kHeight = 384;

EyeIntrinsics Intrinsics() {
  EyeIntrinsics k;
  k.fx = 520;
  k.fy = 515;
  k.cx = 241.3;
  k.cy = 190.8;
  k.width = kWidth;
  k.height = kHeight;
  return k;
}

struct Circle {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double radius = 0;
  int pixels = 0;
};

// Least-squares circle (Kasa) through the non-black pixels of `eye`.
Circle FitCircle(const cv::Mat& eye) {
  Eigen::MatrixXd a(0, 3);
  std::vector<Eigen::Vector3d> rows;
  std::vector<double> rhs;
  for (int v = 0; v < eye.rows; ++v) {
    for (int u = 0; u < eye.cols; ++u) {
      const cv::Vec3b p = eye.at<cv::Vec3b>(v, u);
      if (p[0] + p[1] + p[2] < 60) continue;
      rows.emplace_back(u, v, 1.0);
      rhs.push_back(-(u * u + v * v));
    }
  }
  Circle circle;
  circle.pixels = static_cast<int>(rows.size());
  if (rows.size() < 3) return circle;
  Eigen::MatrixXd m(rows.size(), 3);
  Eigen::VectorXd b(rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    m.row(static_cast<Eigen::Index>(i)) = rows[i].transpose();
    b[static_cast<Eigen::Index>(i)] = rhs[i];
  }
  // u^2 + v^2 + D u + E v + F = 0
  const Eigen::Vector3d def = m.colPivHouseholderQr().solve(b);
  circle.centre = Eigen::Vector2d(-def[0] / 2, -def[1] / 2);
  circle.radius = std::sqrt(circle.centre.squaredNorm() - def[2]);
  return circle;
}

TEST(HaloRenderTest, EachEyesCircleHasTheProjected95PercentRadius) {
  const auto window = testing::MakeHiddenWindow();
  StereoRenderer renderer(kWidth, kHeight);
  const Rigid3 hmd_to_cyclopean =
      FromRotationVector(Eigen::Vector3d(0.03, -0.05, 0.02), Eigen::Vector3d(5, 20, 40));
  const EyeCamera left = EyeFromIntrinsics(Intrinsics(), hmd_to_cyclopean, EyeSide::kLeft, 64);
  const EyeCamera right = EyeFromIntrinsics(Intrinsics(), hmd_to_cyclopean, EyeSide::kRight, 64);
  const EyePair eyes{GlMatricesFromEye(left, 50, 3000), GlMatricesFromEye(right, 50, 3000)};

  // An anisotropic uncertainty (a registration's TRE plus a tip's tracking error), 300 mm away.
  const Eigen::Matrix3d rotation =
      FromRotationVector(Eigen::Vector3d(0.4, -0.3, 0.7), Eigen::Vector3d::Zero()).linear();
  const Eigen::Matrix3d covariance =
      rotation * Eigen::Vector3d(36.0, 10.0, 64.0).asDiagonal() * rotation.transpose();
  HaloMark mark;
  mark.centre_in_hmd = hmd_to_cyclopean.inverse() * Eigen::Vector3d(-15, 10, 300);
  mark.covariance_in_hmd = covariance;
  DrawList list;
  list.halos.push_back(mark);
  renderer.Render(list, eyes);
  const cv::Mat image = renderer.ReadSideBySide();

  for (const auto& [side, eye] : {std::pair{"left", &left}, std::pair{"right", &right}}) {
    UncertainPoint point;
    point.point = mark.centre_in_hmd;
    point.covariance = covariance;
    const Halo expected = ComputeHalo(ComposeSpaam(*eye), point);
    ASSERT_TRUE(expected.on_screen);
    const int x0 = eye == &left ? 0 : kWidth;
    const Circle circle = FitCircle(image(cv::Rect(x0, 0, kWidth, kHeight)));
    std::cout << "measured: " << side << " eye halo radius " << circle.radius
              << " px in the PNG, projected 95 % bound " << expected.radius_95_px
              << " px (3-D bound " << expected.radius_95_mm << " mm); centre off by "
              << (circle.centre - expected.centre_px).norm() << " px\n";
    EXPECT_GT(circle.pixels, 100);
    EXPECT_NEAR(circle.radius, expected.radius_95_px, 1.0) << side;
    EXPECT_LT((circle.centre - expected.centre_px).norm(), 0.5) << side;
    EXPECT_GT(expected.radius_95_px, 10.0);  // large enough that 1 px means something
  }
  // The eyes see the halo differently (parallax): the two centres differ.
  const Circle l = FitCircle(image(cv::Rect(0, 0, kWidth, kHeight)));
  const Circle r = FitCircle(image(cv::Rect(kWidth, 0, kWidth, kHeight)));
  EXPECT_GT((l.centre - r.centre).norm(), 20.0);

  // With its number: text in the halo's colour just right of the ring, level with its centre.
  list.halos[0].label = "4.2 mm";
  renderer.Render(list, eyes);
  const cv::Mat labelled = renderer.ReadSideBySide();
  int text_pixels = 0;
  const int u0 = static_cast<int>(l.centre.x() + l.radius + 3);
  for (int v = static_cast<int>(l.centre.y()) - 10; v <= static_cast<int>(l.centre.y()) + 10; ++v) {
    for (int u = u0; u < std::min(kWidth, u0 + 80); ++u) {
      const cv::Vec3b p = labelled.at<cv::Vec3b>(v, u);
      if (p[0] + p[1] + p[2] > 150) ++text_pixels;
    }
  }
  EXPECT_GT(text_pixels, 20);
}

}  // namespace
}  // namespace ostnav::hmd
