// The plane renderer shared by the tag and board renderers: each sample's ray meets the plane
// where the pinhole model says, the outline's box holds every pixel the plane covers (also under
// strong distortion and steep tilts), and the sensor maps light to the stated grey levels.

#include "sim/camera/plane_renderer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace ostnav::sim {
namespace {

Rigid3 At(double x, double y, double z) {
  Rigid3 t = Rigid3::Identity();
  t.translation() = Eigen::Vector3d(x, y, z);
  return t;
}

SimCamera StronglyDistorted() {
  SimCamera camera;  // 640x480
  camera.fx = camera.fy = 520;
  camera.cx = 321.3;
  camera.cy = 238.1;
  camera.distortion = {-0.12, 0.05, 0.001, -0.0007, 0};
  return camera;
}

TEST(PlaneRenderer, EachPixelSeesThePlanePointOfItsRay) {
  // A frontal plane at 500 mm printed with a ramp: reflectance = (u + 200) / 400. Without
  // distortion the ramp is linear in the pixel, so the mean over a pixel's symmetric samples is
  // the ramp at the pixel centre: u = (x - cx) * z / fx.
  const SimCamera camera;  // 640x480, fx = fy = 600, no distortion
  const PlaneRenderer plane(camera);
  ReflectanceImage light(camera.width, camera.height, 0.5);
  const Rigid3 plane_to_camera = At(0, 0, 500);
  const PlaneRect rect{-200, 200, -150, 150};
  const std::optional<PixelBox> box = plane.OutlineBox(plane_to_camera, rect);
  ASSERT_TRUE(box.has_value());
  plane.Paint(
      plane_to_camera, *box, 4,
      [&](double u, double v) {
        if (u < rect.u_min || u > rect.u_max || v < rect.v_min || v > rect.v_max) return -1.0;
        return (u + 200) / 400;
      },
      light);
  for (int y = 80; y < 400; y += 29) {  // the plane spans x 79.5..559.5, y 59.5..419.5
    for (int x = 100; x < 540; x += 41) {
      const double u = (x - camera.cx) * 500 / camera.fx;
      EXPECT_NEAR(light.row(y)[x], (u + 200) / 400, 1e-6) << "pixel " << x << "," << y;
    }
  }
  // Outside the plane (it spans 240 px each side of cx at this depth) the background stays.
  EXPECT_FLOAT_EQ(light.row(240)[30], 0.5f);
}

TEST(PlaneRenderer, PartlyCoveredPixelsMixThePlaneWithWhatWasThere) {
  // A white frontal plane whose left edge runs through the centre of pixel column 300 covers
  // that column's right half: 2 of its 4 sample columns.
  const SimCamera camera;
  const PlaneRenderer plane(camera);
  ReflectanceImage light(camera.width, camera.height, 0.0);
  const double edge_u = (300 - camera.cx) * 600 / camera.fx;  // at 600 mm, 1 px = 1 mm
  plane.Paint(
      At(0, 0, 600), plane.Everything(), 4,
      [&](double u, double) { return u >= edge_u ? 1.0 : -1.0; }, light);
  EXPECT_FLOAT_EQ(light.row(200)[299], 0.0f);
  EXPECT_FLOAT_EQ(light.row(200)[300], 0.5f);
  EXPECT_FLOAT_EQ(light.row(200)[301], 1.0f);
}

TEST(PlaneRenderer, TheOutlineBoxHoldsEveryPixelThePlaneCovers) {
  // Painting only the box must give exactly what painting the whole image gives, for steeply
  // tilted plates under strong barrel distortion (whose edges bow between their corners).
  const PlaneRenderer plane(StronglyDistorted());
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-1.1, 1.1), offset(-120, 120), depth(150, 600);
  int painted = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const Rigid3 plate_to_camera =
        FromRotationVector(Eigen::Vector3d(angle(rng), angle(rng), angle(rng)),
                           {offset(rng), offset(rng), depth(rng)});
    if (!PlaneRenderer::FacesCamera(plate_to_camera)) continue;
    const PlaneRect rect{-30, 30, -30, 30};
    const std::optional<PixelBox> box = plane.OutlineBox(plate_to_camera, rect);
    if (!box) continue;
    const auto white_plate = [&](double u, double v) {
      return std::abs(u) <= 30 && std::abs(v) <= 30 ? 1.0 : -1.0;
    };
    ReflectanceImage in_box(640, 480, 0.5), everywhere(640, 480, 0.5);
    plane.Paint(plate_to_camera, *box, 2, white_plate, in_box);
    plane.Paint(plate_to_camera, plane.Everything(), 2, white_plate, everywhere);
    ASSERT_EQ(in_box.values, everywhere.values) << "trial " << trial;
    painted += box->x1 >= box->x0;
  }
  EXPECT_GE(painted, 15);  // most trials put a plate in view
}

TEST(PlaneRenderer, OutlineBoxSaysBehindAndOutsideTheImage) {
  const PlaneRenderer plane(SimCamera{});
  const PlaneRect rect{-20, 20, -20, 20};
  // Tilted by 1.2 rad about x at 10 mm: the plate's edges reach 18.6 mm behind and before it.
  const Rigid3 through_the_camera = At(0, 0, 10) * FromRotationVector(Eigen::Vector3d(1.2, 0, 0));
  EXPECT_FALSE(plane.OutlineBox(through_the_camera, rect).has_value());
  const std::optional<PixelBox> outside = plane.OutlineBox(At(5000, 0, 500), rect);
  ASSERT_TRUE(outside.has_value());
  EXPECT_LT(outside->x1, outside->x0);  // empty
  const std::optional<PixelBox> centre = plane.OutlineBox(At(0, 0, 600), rect);
  ASSERT_TRUE(centre.has_value());  // 40 px across the principal point, 2 px of margin
  EXPECT_EQ(centre->x0, static_cast<int>(std::floor(319.5 - 20)) - 2);
  EXPECT_EQ(centre->x1, static_cast<int>(std::ceil(319.5 + 20)) + 2);
  EXPECT_TRUE(PlaneRenderer::FacesCamera(At(0, 0, 600)));
  EXPECT_FALSE(PlaneRenderer::FacesCamera(
      At(0, 0, 600) * FromRotationVector(Eigen::Vector3d(0, 3.14159265358979, 0))));
}

TEST(PlaneRenderer, ExposeMapsLightToTheStatedGreyLevels) {
  ReflectanceImage light(16, 8, 0.0);
  for (int x = 8; x < 16; ++x)
    for (int y = 0; y < 8; ++y) light.row(y)[x] = 1.0f;
  RenderOptions options;
  options.blur_sigma_px = 0;
  options.noise_sigma_grey = 0;
  const GrayImage image = Expose(light, options);
  EXPECT_EQ(image.at(0, 0), 25);    // black at exposure 1
  EXPECT_EQ(image.at(15, 7), 225);  // white
  options.exposure = 1.5;
  EXPECT_EQ(Expose(light, options).at(15, 7), 255);  // saturates
  options.exposure = 1;
  options.noise_sigma_grey = 2;
  EXPECT_EQ(Expose(light, options).pixels, Expose(light, options).pixels);  // seeded
  options.supersampling = 17;
  EXPECT_THROW(CheckRenderOptions(options), std::invalid_argument);
  SimCamera tiny;
  tiny.width = tiny.height = 4;
  EXPECT_THROW(PlaneRenderer{tiny}, std::invalid_argument);
}

}  // namespace
}  // namespace ostnav::sim
