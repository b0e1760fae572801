// Pixel-exact stereo rendering: small spheres at known positions (a grid of accuracy-block-like
// holes 0.3-0.6 m in front of the eyes), rendered offscreen through the real GL path with a known
// eye calibration, land where the calibration projects their centres.

#include "hmd_client/gpu_mesh.h"
#include "hmd_client/shapes.h"
#include "hmd_client/stereo_renderer.h"
#include "tests/hmd_client/render_test_support.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <cmath>

namespace ostnav::hmd {
namespace {

using testing::FindBlobs;
using testing::MakeHiddenWindow;

constexpr int kWidth = 640;
constexpr int kHeight = 512;

EyeIntrinsics TestIntrinsics() {
  EyeIntrinsics k;
  k.fx = 700.0;
  k.fy = 705.0;
  k.skew = 0.0;
  k.cx = 321.3;  // off-centre on purpose: a half-pixel mistake would show
  k.cy = 250.6;
  k.width = kWidth;
  k.height = kHeight;
  return k;
}

// The HMD marker sits above and in front of the eyes, a little rotated: an honest calibration.
Rigid3 HmdToCyclopeanEye() {
  return FromRotationVector(Eigen::Vector3d(0.05, -0.08, 0.03), Eigen::Vector3d(12, 45, 70));
}

// Hole centres in the cyclopean eye frame (vision convention: z forward), 4 x 3 at three depths.
std::vector<Eigen::Vector3d> HolesInEye() {
  std::vector<Eigen::Vector3d> holes;
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 4; ++col) {
      const double depth = 300.0 + 100.0 * ((row + col) % 4);
      const double x = (-0.3 + 0.2 * col) * depth;
      const double y = (-0.22 + 0.22 * row) * depth;
      holes.emplace_back(x + 3.0, y - 2.0, depth);
    }
  }
  return holes;
}

TEST(StereoRenderTest, SphereCentroidsLandOnTheCalibratedProjectionInBothEyes) {
  const auto window = MakeHiddenWindow();
  const EyeCamera left =
      EyeFromIntrinsics(TestIntrinsics(), HmdToCyclopeanEye(), EyeSide::kLeft, 64);
  const EyeCamera right =
      EyeFromIntrinsics(TestIntrinsics(), HmdToCyclopeanEye(), EyeSide::kRight, 64);
  const EyePair eyes{GlMatricesFromEye(left, 50, 2000), GlMatricesFromEye(right, 50, 2000)};

  StereoRenderer renderer(kWidth, kHeight);
  const int sphere =
      renderer.AddMesh(GpuMesh::Triangles(SphereMesh(Eigen::Vector3d::Zero(), 1.5, 48)));
  DrawList list;
  std::vector<Eigen::Vector3d> holes_in_hmd;
  for (const Eigen::Vector3d& hole_in_eye : HolesInEye()) {
    const Eigen::Vector3d hole_in_hmd = HmdToCyclopeanEye().inverse() * hole_in_eye;
    holes_in_hmd.push_back(hole_in_hmd);
    DrawItem item;
    item.mesh = sphere;
    item.object_to_hmd = Rigid3(Eigen::Translation3d(hole_in_hmd));
    item.style = DrawStyle::kUnlit;
    list.items.push_back(item);
  }
  renderer.Render(list, eyes);
  const cv::Mat image = renderer.ReadSideBySide();
  ASSERT_EQ(image.cols, 2 * kWidth);
  ASSERT_EQ(image.rows, kHeight);
  cv::imwrite(std::string(OSTNAV_BINARY_DIR) + "/stereo_render_test.png", image);

  const std::vector<testing::Blob> blobs = FindBlobs(image);
  ASSERT_EQ(blobs.size(), 2 * holes_in_hmd.size());
  double worst_px = 0;
  for (const auto& [eye, offset] : {std::pair{&left, 0}, std::pair{&right, kWidth}}) {
    const SpaamMatrix g = ComposeSpaam(*eye);
    for (const Eigen::Vector3d& hole : holes_in_hmd) {
      const auto projected = ProjectWithSpaam(g, hole);
      ASSERT_TRUE(projected && projected->in_front);
      const Eigen::Vector2d expected = projected->pixel + Eigen::Vector2d(offset, 0);
      double nearest = 1e9;
      for (const testing::Blob& blob : blobs)
        nearest = std::min(nearest, (blob.centroid - expected).norm());
      EXPECT_LT(nearest, 0.5) << "hole " << hole.transpose() << " expected at "
                              << expected.transpose();
      worst_px = std::max(worst_px, nearest);
    }
  }
  std::printf("worst centroid error %.3f px over %zu spheres per eye\n", worst_px,
              holes_in_hmd.size());
}

TEST(StereoRenderTest, RefusesAnEyeOfAnotherSizeAndAnUnknownMesh) {
  const auto window = MakeHiddenWindow();
  StereoRenderer renderer(kWidth, kHeight);
  EyeIntrinsics k = TestIntrinsics();
  const EyeCamera eye = EyeFromIntrinsics(k, Rigid3::Identity(), EyeSide::kLeft, 64);
  const GlEyeMatrices gl = GlMatricesFromEye(eye, 50, 2000);
  DrawList list;
  list.items.push_back(DrawItem{});  // mesh -1
  EXPECT_THROW(renderer.Render(list, EyePair{gl, gl}), std::invalid_argument);
  k.width = kWidth / 2;
  const GlEyeMatrices small =
      GlMatricesFromEye(EyeFromIntrinsics(k, Rigid3::Identity(), EyeSide::kLeft, 64), 50, 2000);
  EXPECT_THROW(renderer.Render(DrawList{}, EyePair{small, small}), std::invalid_argument);
}

}  // namespace
}  // namespace ostnav::hmd
