// Translucent models drawn back to front for each eye: a translucent phantom around an opaque
// lesion, and a translucent skin in front of both, listed nearest first on purpose. The pixel
// over the lesion must be the lesion tinted by the phantom, then by the skin (blending
// c = a src + (1 - a) dst in that order), in both eyes.

#include "hmd_client/shapes.h"
#include "hmd_client/stereo_renderer.h"
#include "tests/hmd_client/render_test_support.h"

#include <gtest/gtest.h>

namespace ostnav::hmd {
namespace {

constexpr int kWidth = 320;
constexpr int kHeight = 256;

Eigen::Vector3d Blend(const Eigen::Vector3d& destination, const Eigen::Vector4f& source) {
  const double a = source[3];
  return a * source.head<3>().cast<double>() + (1 - a) * destination;
}

TEST(TranslucencyRenderTest, TranslucentPhantomOverAnOpaqueLesionBlendsBackToFront) {
  const auto window = testing::MakeHiddenWindow();
  StereoRenderer renderer(kWidth, kHeight);
  EyeIntrinsics k;
  k.fx = k.fy = 300;
  k.cx = 159.5;
  k.cy = 127.5;
  k.width = kWidth;
  k.height = kHeight;
  // HMD frame = the cyclopean eye (z forward); IPD 0 so both eyes look at the same pixel.
  const EyePair eyes{
      GlMatricesFromEye(EyeFromIntrinsics(k, Rigid3::Identity(), EyeSide::kLeft, 0), 50, 3000),
      GlMatricesFromEye(EyeFromIntrinsics(k, Rigid3::Identity(), EyeSide::kRight, 0), 50, 3000)};
  const int lesion = renderer.AddMesh(GpuMesh::Triangles(SphereMesh({0, 0, 500}, 10)));
  const int phantom = renderer.AddMesh(GpuMesh::Triangles(SphereMesh({0, 0, 500}, 60)));
  const int skin = renderer.AddMesh(GpuMesh::Triangles(BoxMesh({0, 0, 400}, {300, 300, 2})));
  const Eigen::Vector4f lesion_colour(1, 0, 0, 1);
  const Eigen::Vector4f phantom_colour(1, 1, 0, 0.5f);
  const Eigen::Vector4f skin_colour(0, 0.3f, 1, 0.5f);
  DrawList list;
  for (const auto& [mesh, colour] :
       {std::pair{skin, skin_colour}, std::pair{phantom, phantom_colour},
        std::pair{lesion, lesion_colour}}) {
    DrawItem item;
    item.mesh = mesh;
    item.colour = colour;
    item.style = DrawStyle::kUnlit;  // exact colours
    list.items.push_back(item);
  }
  renderer.Render(list, eyes);
  const cv::Mat image = renderer.ReadSideBySide();

  // Over the lesion: the phantom's far half is hidden behind the opaque lesion, its near surface
  // and both faces of the thin skin lie in front.
  Eigen::Vector3d expected = lesion_colour.head<3>().cast<double>();
  expected = Blend(expected, phantom_colour);
  expected = Blend(Blend(expected, skin_colour), skin_colour);
  // Beside the lesion, inside the phantom: both of its surfaces, then the skin.
  Eigen::Vector3d beside = Eigen::Vector3d::Zero();
  beside = Blend(Blend(beside, phantom_colour), phantom_colour);
  beside = Blend(Blend(beside, skin_colour), skin_colour);
  for (const int x0 : {0, kWidth}) {
    for (const auto& [u, v, want] :
         {std::tuple{160, 128, expected}, std::tuple{160 + 25, 128, beside}}) {
      const cv::Vec3b p = image.at<cv::Vec3b>(v, x0 + u);
      const Eigen::Vector3d rgb(p[2] / 255.0, p[1] / 255.0, p[0] / 255.0);
      EXPECT_LT((rgb - want).cwiseAbs().maxCoeff(), 3.0 / 255.0)
          << "eye at x0 " << x0 << ", pixel " << u << "," << v << ": got " << rgb.transpose()
          << ", want " << want.transpose();
    }
  }
  // Drawn in the listed order (skin first) the lesion would read (0.625, 0.6125, 0.375) instead:
  // the test tells the two apart.
  EXPECT_GT((expected - Eigen::Vector3d(0.625, 0.6125, 0.375)).norm(), 0.2);
}

}  // namespace
}  // namespace ostnav::hmd
