// Eye projection: the GL matrices reproduce G's pixels exactly, with the right handedness and
// pixel-centre convention, and the RQ decomposition round-trips.

#include "hmd_client/eye_projection.h"

#include <gtest/gtest.h>

#include <random>

namespace ostnav {
namespace {

// A plausible OST display: 1280x720 per eye, about 40 degrees wide, slightly off-centre.
EyeIntrinsics DisplayIntrinsics() {
  EyeIntrinsics k;
  k.fx = 1750.0;
  k.fy = 1745.0;
  k.skew = 1.5;
  k.cx = 655.3;
  k.cy = 352.8;
  k.width = 1280;
  k.height = 720;
  return k;
}

// The eye about 80 mm behind and below the HMD marker, looking roughly along its -y axis.
EyeCamera TrueEye() {
  EyeCamera eye;
  eye.intrinsics = DisplayIntrinsics();
  eye.hmd_to_eye =
      FromRotationVector(Eigen::Vector3d(1.7, 0.2, -0.1), Eigen::Vector3d(-32, 15, 80));
  return eye;
}

// Points 200-1500 mm in front of the eye, inside and outside the display.
std::vector<Eigen::Vector3d> PointsInFrontInHmd(const EyeCamera& eye, int count, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> lateral(-0.5, 0.5);
  std::uniform_real_distribution<double> depth(200.0, 1500.0);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < count; ++i) {
    const double z = depth(rng);
    const Eigen::Vector3d in_eye(lateral(rng) * z, lateral(rng) * z * 0.6, z);
    points.push_back(eye.hmd_to_eye.inverse() * in_eye);
  }
  return points;
}

TEST(EyeProjection, GpuPathMatchesSpaamProjectionForManyPoints) {
  const EyeCamera eye = TrueEye();
  // G at an arbitrary scale and sign, as a DLT returns it.
  const SpaamMatrix g = -3.7 * ComposeSpaam(eye);
  const auto points = PointsInFrontInHmd(eye, 1000, 7);
  const GlEyeMatrices gl = GlMatricesFromSpaam(g, 1280, 720, points[0], 50.0, 5000.0);
  double worst_px = 0;
  for (const Eigen::Vector3d& p : points) {
    const auto analytic = ProjectWithSpaam(g, p);
    const auto gpu = ProjectLikeGpu(gl, p);
    ASSERT_TRUE(analytic && gpu);
    const Eigen::Vector2d gpu_pixel = PixelFromGlWindow(gpu->window.head<2>(), gl.height);
    worst_px = std::max(worst_px, (gpu_pixel - analytic->pixel).norm());
    EXPECT_GT(gpu->window.z(), 0.0);
    EXPECT_LT(gpu->window.z(), 1.0);
  }
  EXPECT_LT(worst_px, 1e-6);
}

TEST(EyeProjection, SpaamFromGlIsTheProjectionTheGpuApplies) {
  const EyeCamera eye = TrueEye();
  const GlEyeMatrices gl = GlMatricesFromEye(eye, 50.0, 5000.0);
  const SpaamMatrix g = SpaamFromGl(gl);
  double worst_px = 0;
  for (const Eigen::Vector3d& p : PointsInFrontInHmd(eye, 1000, 8)) {
    const auto from_gl = ProjectWithSpaam(g, p);
    const auto gpu = ProjectLikeGpu(gl, p);
    ASSERT_TRUE(from_gl && gpu);
    EXPECT_TRUE(from_gl->in_front);
    const Eigen::Vector2d gpu_pixel = PixelFromGlWindow(gpu->window.head<2>(), gl.height);
    worst_px = std::max(worst_px, (gpu_pixel - from_gl->pixel).norm());
  }
  EXPECT_LT(worst_px, 1e-6);
}

TEST(EyeProjection, DecompositionRoundTrip) {
  const EyeCamera truth = TrueEye();
  const SpaamMatrix g = 0.02 * ComposeSpaam(truth);
  const EyeCamera eye = DecomposeSpaam(g, 1280, 720, PointsInFrontInHmd(truth, 1, 3)[0]);
  EXPECT_NEAR(eye.intrinsics.fx, truth.intrinsics.fx, 1e-6);
  EXPECT_NEAR(eye.intrinsics.fy, truth.intrinsics.fy, 1e-6);
  EXPECT_NEAR(eye.intrinsics.skew, truth.intrinsics.skew, 1e-6);
  EXPECT_NEAR(eye.intrinsics.cx, truth.intrinsics.cx, 1e-6);
  EXPECT_NEAR(eye.intrinsics.cy, truth.intrinsics.cy, 1e-6);
  EXPECT_LT((eye.hmd_to_eye.linear() - truth.hmd_to_eye.linear()).norm(), 1e-9);
  EXPECT_LT((eye.hmd_to_eye.translation() - truth.hmd_to_eye.translation()).norm(), 1e-6);
  EXPECT_LT((eye.EyeInHmd() - truth.EyeInHmd()).norm(), 1e-6);
  // G's null vector is the eye's centre.
  EXPECT_LT((g * eye.EyeInHmd().homogeneous()).norm(), 1e-9 * g.norm());
  // The sign is chosen by the point in front, whatever the sign of G.
  const EyeCamera flipped = DecomposeSpaam(-g, 1280, 720, PointsInFrontInHmd(truth, 1, 3)[0]);
  EXPECT_LT((flipped.hmd_to_eye.matrix() - eye.hmd_to_eye.matrix()).norm(), 1e-9);
}

TEST(EyeProjection, RightInTheEyeIsRightOnScreenAndUpIsUp) {
  EyeCamera eye;
  eye.intrinsics = DisplayIntrinsics();
  eye.intrinsics.skew = 0;
  const GlEyeMatrices gl = GlMatricesFromEye(eye, 10, 10000);
  const auto centre = ProjectLikeGpu(gl, Eigen::Vector3d(0, 0, 500));
  const auto right = ProjectLikeGpu(gl, Eigen::Vector3d(50, 0, 500));
  const auto down = ProjectLikeGpu(gl, Eigen::Vector3d(0, 50, 500));  // vision y is down
  const auto behind = ProjectLikeGpu(gl, Eigen::Vector3d(0, 0, -500));
  ASSERT_TRUE(centre && right && down && behind);
  EXPECT_TRUE(centre->inside_clip_volume);
  EXPECT_FALSE(behind->inside_clip_volume);
  EXPECT_GT(right->window.x(), centre->window.x());
  EXPECT_LT(down->window.y(), centre->window.y());  // GL window y is up
  const Eigen::Vector2d down_pixel = PixelFromGlWindow(down->window.head<2>(), gl.height);
  EXPECT_GT(down_pixel.y(), PixelFromGlWindow(centre->window.head<2>(), gl.height).y());
  // The principal point lands on pixel (cx, cy): in GL window units (cx + 0.5, h - 0.5 - cy).
  EXPECT_NEAR(centre->window.x(), eye.intrinsics.cx + 0.5, 1e-9);
  EXPECT_NEAR(centre->window.y(), 720 - 0.5 - eye.intrinsics.cy, 1e-9);
  // Near and far planes map to depths 0 and 1.
  EXPECT_NEAR(ProjectLikeGpu(gl, Eigen::Vector3d(0, 0, 10))->window.z(), 0.0, 1e-9);
  EXPECT_NEAR(ProjectLikeGpu(gl, Eigen::Vector3d(0, 0, 10000))->window.z(), 1.0, 1e-9);
}

TEST(EyeProjection, TopLeftPixelCentreIsOrigin) {
  EyeCamera eye;
  eye.intrinsics = DisplayIntrinsics();
  const GlEyeMatrices gl = GlMatricesFromEye(eye, 10, 10000);
  // A point whose SPAAM pixel is (0, 0) is drawn at GL window (0.5, h - 0.5): the centre of the
  // top-left pixel.
  const Eigen::Vector3d ray = eye.intrinsics.K().inverse() * Eigen::Vector3d(0, 0, 1);
  const auto gpu = ProjectLikeGpu(gl, 400 * ray);
  ASSERT_TRUE(gpu);
  EXPECT_NEAR(gpu->window.x(), 0.5, 1e-9);
  EXPECT_NEAR(gpu->window.y(), 719.5, 1e-9);
  EXPECT_LT(GlWindowFromPixel(PixelFromGlWindow({3.25, 7.5}, 720), 720).x() - 3.25, 1e-12);
}

TEST(EyeProjection, StereoEyesFromIntrinsicsAndIpd) {
  EyeIntrinsics k = DisplayIntrinsics();
  k.skew = 0;
  const Rigid3 hmd_to_cyclops = FromRotationVector({0, 0.3, 0}, {5, -10, 90});
  const EyeCamera left = EyeFromIntrinsics(k, hmd_to_cyclops, EyeSide::kLeft, 64);
  const EyeCamera right = EyeFromIntrinsics(k, hmd_to_cyclops, EyeSide::kRight, 64);
  const Rigid3 cyclops_to_hmd = hmd_to_cyclops.inverse();
  EXPECT_LT((left.EyeInHmd() - cyclops_to_hmd * Eigen::Vector3d(-32, 0, 0)).norm(), 1e-9);
  EXPECT_LT((right.EyeInHmd() - cyclops_to_hmd * Eigen::Vector3d(32, 0, 0)).norm(), 1e-9);
  // A point straight ahead of the cyclopean eye appears right of centre to the left eye.
  const Eigen::Vector3d ahead = cyclops_to_hmd * Eigen::Vector3d(0, 0, 600);
  const auto in_left = ProjectWithSpaam(ComposeSpaam(left), ahead);
  const auto in_right = ProjectWithSpaam(ComposeSpaam(right), ahead);
  ASSERT_TRUE(in_left && in_right);
  EXPECT_NEAR(in_left->pixel.x() - k.cx, k.fx * 32 / 600, 1e-9);
  EXPECT_NEAR(in_right->pixel.x() - k.cx, -k.fx * 32 / 600, 1e-9);
}

TEST(EyeProjection, BadInputIsRefusedWithAReason) {
  const EyeCamera eye = TrueEye();
  SpaamMatrix singular = ComposeSpaam(eye);
  singular.col(2) = singular.col(0);
  const Eigen::Vector3d front = PointsInFrontInHmd(eye, 1, 1)[0];
  EXPECT_THROW(DecomposeSpaam(singular, 1280, 720, front), GeometryError);
  SpaamMatrix nan = ComposeSpaam(eye);
  nan(1, 1) = std::nan("");
  EXPECT_THROW(DecomposeSpaam(nan, 1280, 720, front), GeometryError);
  // A mirrored display (u flipped without flipping anything else) is not a pinhole camera.
  SpaamMatrix mirrored = ComposeSpaam(eye);
  mirrored.row(0) = -mirrored.row(0);
  try {
    DecomposeSpaam(mirrored, 1280, 720, front);
    FAIL() << "mirrored camera accepted";
  } catch (const GeometryError& e) {
    EXPECT_NE(std::string(e.what()).find("mirrored"), std::string::npos);
  }
  EXPECT_THROW(GlMatricesFromEye(eye, 0, 100), GeometryError);
  EXPECT_THROW(GlMatricesFromEye(eye, 100, 50), GeometryError);
}

}  // namespace
}  // namespace ostnav
