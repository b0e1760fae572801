// The simulated camera: real tag36h11 bitmaps, exact ground-truth corners, and the sensor effects
// (noise, exposure, occlusion) doing what they say.

#include "sim/camera/tag_bitmap.h"
#include "sim/camera/tag_renderer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

namespace ostnav::sim {
namespace {

SimTagBody OneTag(int id, double size_mm, const Rigid3& tag_to_camera) {
  SimTagBody body;
  body.name = "Plate";
  body.tags.push_back({id, size_mm, Rigid3::Identity()});
  body.body_to_camera = tag_to_camera;
  return body;
}

Rigid3 At(double x, double y, double z) {
  Rigid3 t = Rigid3::Identity();
  t.translation() = Eigen::Vector3d(x, y, z);
  return t;
}

TEST(TagBitmap, Tag36h11HasTheLibraryLayoutAndDistinctCodes) {
  EXPECT_EQ(TagFamilySize("tag36h11"), 587);
  const TagBitmap tag = MakeTagBitmap("tag36h11", 0);
  ASSERT_EQ(tag.total_width, 10);
  ASSERT_EQ(tag.width_at_border, 8);
  for (int i = 0; i < 10; ++i) {  // white outer ring, black border ring
    EXPECT_EQ(tag.at(i, 0), 255);
    EXPECT_EQ(tag.at(0, i), 255);
    EXPECT_EQ(tag.at(i, 9), 255);
    EXPECT_EQ(tag.at(9, i), 255);
  }
  for (int i = 1; i < 9; ++i) {
    EXPECT_EQ(tag.at(i, 1), 0);
    EXPECT_EQ(tag.at(1, i), 0);
    EXPECT_EQ(tag.at(i, 8), 0);
    EXPECT_EQ(tag.at(8, i), 0);
  }
  std::set<std::string> codes;  // (a set of vectors trips a GCC 12 -O3 false positive)
  for (int id = 0; id < 587; id += 7) {
    const TagBitmap b = MakeTagBitmap("tag36h11", id);
    codes.insert(std::string(b.cells.begin(), b.cells.end()));
  }
  EXPECT_EQ(codes.size(), 84u);
  EXPECT_THROW(MakeTagBitmap("tag36h11", 587), std::invalid_argument);
  EXPECT_THROW(MakeTagBitmap("tag99h1", 0), std::invalid_argument);
}

TEST(TagRenderer, CornersArePinholeProjectionsWithoutDistortion) {
  SimCamera camera;  // 640x480, fx = fy = 600, no distortion
  TagRenderer renderer(camera);
  const Rigid3 tag_to_camera = FromRotationVector(Eigen::Vector3d(0.3, -0.2, 0.1), {20, -10, 400});
  const RenderedFrame frame = renderer.Render({OneTag(5, 40, tag_to_camera)}, {});
  ASSERT_EQ(frame.tags.size(), 1u);
  const TagTruth& truth = frame.tags[0];
  EXPECT_TRUE(truth.in_view);
  const double h = 20;
  const Eigen::Vector3d corners[4] = {{-h, h, 0}, {h, h, 0}, {h, -h, 0}, {-h, -h, 0}};
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3d p = tag_to_camera * corners[i];
    EXPECT_NEAR(truth.corners_px[i].x(), 600 * p.x() / p.z() + 319.5, 1e-9);
    EXPECT_NEAR(truth.corners_px[i].y(), 600 * p.y() / p.z() + 239.5, 1e-9);
  }
}

TEST(TagRenderer, FrontalTagShowsItsCellsWhereTheGroundTruthSaysAndTheRestIsBackground) {
  SimCamera camera;
  TagRenderer renderer(camera);
  RenderOptions options;
  options.blur_sigma_px = 0;
  options.noise_sigma_grey = 0;
  // 80 mm tag at 600 mm: 80 px, 10 px per cell, centred on the principal point.
  const RenderedFrame frame = renderer.Render({OneTag(0, 80, At(0, 0, 600))}, options);
  const TagBitmap bitmap = MakeTagBitmap("tag36h11", 0);
  const TagTruth& truth = frame.tags[0];
  // The top-left corner (library corner 3) is the top-left of the black square.
  EXPECT_NEAR(truth.corners_px[3].x(), 319.5 - 40, 1e-9);
  EXPECT_NEAR(truth.corners_px[3].y(), 239.5 - 40, 1e-9);
  for (int row = 0; row < 10; ++row) {
    for (int column = 0; column < 10; ++column) {
      // Cell (column, row) has its centre 10 px per cell from the bitmap's top-left at -50 px.
      const int x = static_cast<int>(std::lround(319.5 - 50 + 10 * column + 5 - 0.5));
      const int y = static_cast<int>(std::lround(239.5 - 50 + 10 * row + 5 - 0.5));
      const int expected = bitmap.at(column, row) ? 225 : 25;
      EXPECT_EQ(frame.image.at(x, y), expected) << "cell " << column << "," << row;
    }
  }
  EXPECT_EQ(frame.image.at(10, 10), 125);  // background reflectance 0.5
}

TEST(TagRenderer, NoiseHasTheStatedSigmaAndIsSeeded) {
  SimCamera camera;
  TagRenderer renderer(camera);
  RenderOptions options;
  options.noise_sigma_grey = 3;
  options.seed = 42;
  const RenderedFrame a = renderer.Render({}, options);
  const RenderedFrame b = renderer.Render({}, options);
  EXPECT_EQ(a.image.pixels, b.image.pixels);
  double sum = 0, sum2 = 0;
  for (std::uint8_t v : a.image.pixels) {
    sum += v;
    sum2 += double(v) * v;
  }
  const double n = a.image.pixels.size();
  const double mean = sum / n;
  const double sigma = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 125, 0.05);
  EXPECT_NEAR(sigma, 3.0, 0.1);  // rounding to integers adds 1/12 grey^2
}

TEST(TagRenderer, OverExposureSaturatesAndOccludersCoverWhatTheySay) {
  SimCamera camera;
  TagRenderer renderer(camera);
  RenderOptions options;
  options.blur_sigma_px = 0;
  options.noise_sigma_grey = 0;
  options.exposure = 1.5;
  // An occluder over the left half of an 80 px tag centred on the principal point.
  options.occluders.push_back({0, 0, 319.5, 479, 0.2});
  const RenderedFrame frame = renderer.Render({OneTag(0, 80, At(0, 0, 600))}, options);
  EXPECT_EQ(frame.image.at(364, 194), 255);  // white cell: 1.5 * 225 clips
  EXPECT_EQ(frame.image.at(400, 10), 188);   // background: 1.5 * 125
  EXPECT_NEAR(frame.tags[0].occluded_fraction, 0.5, 0.051);
  EXPECT_EQ(frame.image.at(100, 240), static_cast<int>(std::lround(1.5 * (25 + 200 * 0.2))));
}

TEST(TagRenderer, TagFacingAwayOrBehindIsNotInView) {
  SimCamera camera;
  TagRenderer renderer(camera);
  const Rigid3 away = At(0, 0, 500) * FromRotationVector(Eigen::Vector3d(0, 3.14159265358979, 0));
  const RenderedFrame frame =
      renderer.Render({OneTag(1, 40, away), OneTag(2, 40, At(0, 0, -500))}, {});
  EXPECT_FALSE(frame.tags[0].in_view);
  EXPECT_FALSE(frame.tags[1].in_view);
}

TEST(TagRenderer, RefusesBadOptions) {
  SimCamera camera;
  TagRenderer renderer(camera);
  RenderOptions options;
  options.supersampling = 0;
  EXPECT_THROW(renderer.Render({}, options), std::invalid_argument);
  EXPECT_THROW(renderer.Render({OneTag(9999, 40, At(0, 0, 500))}, {}), std::invalid_argument);
  EXPECT_THROW(TagRenderer(camera, "nonsense"), std::invalid_argument);
}

}  // namespace
}  // namespace ostnav::sim
