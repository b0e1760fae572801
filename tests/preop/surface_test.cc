// Surfaces of known shapes in a tilted, anisotropic grid: volume and area against the analytic
// values, positions in LPS (the orientation honoured), and the Hausdorff distance that
// decimation and smoothing keep.
#include "preop/surface.h"
#include "preop/segmentation.h"

#include "registration/triangle_mesh.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <functional>
#include <iostream>

namespace ostnav::preop {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr float kInsideHu = 1000.f;

// A grid tilted 25 degrees about (1, 2, 3), spacing 0.8 x 0.9 x 1.3 mm, origin away from 0.
VolumeGeometry TiltedGeometry() {
  VolumeGeometry g;
  g.size = {80, 72, 52};
  g.spacing_mm = {0.8, 0.9, 1.3};
  g.direction = Eigen::AngleAxisd(25 * kPi / 180, Eigen::Vector3d(1, 2, 3).normalized()).matrix();
  g.origin_lps_mm = Eigen::Vector3d(-40, 25, 110);
  return g;
}

Eigen::Vector3d GridCentre(const VolumeGeometry& g) {
  return g.IndexToLps((g.size.cast<double>() - Eigen::Vector3d::Ones()) / 2);
}

// A CT of 0 HU with kInsideHu inside `inside` (LPS mm): each voxel the mean of 5 x 5 x 5
// samples, as a scanner's partial volume.
CtVolume ShapeVolume(const VolumeGeometry& g,
                     const std::function<bool(const Eigen::Vector3d&)>& inside) {
  CtVolume ct;
  ct.geometry = g;
  ct.hu.resize(g.VoxelCount());
  const Eigen::Matrix3d step = g.direction * g.spacing_mm.asDiagonal();
  constexpr int n = 5;
  for (int k = 0; k < g.size.z(); ++k) {
    for (int j = 0; j < g.size.y(); ++j) {
      for (int i = 0; i < g.size.x(); ++i) {
        const Eigen::Vector3d centre = g.IndexToLps(Eigen::Vector3d(i, j, k));
        int count = 0;
        for (int c = 0; c < n; ++c) {
          for (int b = 0; b < n; ++b) {
            for (int a = 0; a < n; ++a) {
              const Eigen::Vector3d offset((a + 0.5) / n - 0.5, (b + 0.5) / n - 0.5,
                                           (c + 0.5) / n - 0.5);
              count += inside(centre + step * offset);
            }
          }
        }
        ct.hu[g.Offset(i, j, k)] = kInsideHu * static_cast<float>(count) / (n * n * n);
      }
    }
  }
  return ct;
}

struct Sphere {
  Eigen::Vector3d centre;
  double radius;
  bool operator()(const Eigen::Vector3d& p) const { return (p - centre).norm() <= radius; }
  double Volume() const { return 4.0 / 3.0 * kPi * radius * radius * radius; }
  double Area() const { return 4 * kPi * radius * radius; }
};

// A cylinder with hemispherical ends (a capsule): a grid of 1.3 mm cannot resolve a sharp rim,
// which partial volume rounds off (a flat-ended cylinder loses 1.8 % of its area so).
struct Cylinder {
  Eigen::Vector3d centre;
  Eigen::Vector3d axis;  // unit
  double radius;
  double length;  // of the straight part
  bool operator()(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d d = p - centre;
    const double along = std::clamp(d.dot(axis), -length / 2, length / 2);
    return (d - along * axis).norm() <= radius;
  }
  double Volume() const {
    return kPi * radius * radius * length + 4.0 / 3.0 * kPi * std::pow(radius, 3);
  }
  double Area() const { return 2 * kPi * radius * length + 4 * kPi * radius * radius; }
};

SurfaceOptions NoSmoothing() {
  SurfaceOptions options;
  options.smoothing_iterations = 0;
  return options;
}

class SurfaceTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    geometry_ = new VolumeGeometry(TiltedGeometry());
    sphere_ = new Sphere{GridCentre(*geometry_) + Eigen::Vector3d(3, -2, 1), 17.0};
    sphere_ct_ = new CtVolume(ShapeVolume(*geometry_, *sphere_));
  }
  static void TearDownTestSuite() {
    delete sphere_ct_;
    delete sphere_;
    delete geometry_;
  }
  static VolumeGeometry* geometry_;
  static Sphere* sphere_;
  static CtVolume* sphere_ct_;
};
VolumeGeometry* SurfaceTest::geometry_ = nullptr;
Sphere* SurfaceTest::sphere_ = nullptr;
CtVolume* SurfaceTest::sphere_ct_ = nullptr;

TEST_F(SurfaceTest, SphereIsoSurfaceHasTheAnalyticVolumeAndAreaAndSitsWhereItIsInLps) {
  const registration::TriangleMesh mesh = IsoSurface(*sphere_ct_, kInsideHu / 2, NoSmoothing());
  const SurfaceMeasures measures = MeasureSurface(mesh);
  std::cout << "sphere: volume " << measures.volume_mm3 << " (" << sphere_->Volume() << "), area "
            << measures.area_mm2 << " (" << sphere_->Area() << "), " << measures.triangles
            << " triangles\n";
  EXPECT_TRUE(measures.closed());
  EXPECT_NEAR(measures.volume_mm3, sphere_->Volume(), 0.01 * sphere_->Volume());
  EXPECT_NEAR(measures.area_mm2, sphere_->Area(), 0.01 * sphere_->Area());
  // Every vertex on the sphere, in LPS: a wrong direction or spacing would move or squash it.
  double worst = 0;
  for (const Eigen::Vector3d& v : mesh.vertices) {
    worst = std::max(worst, std::abs((v - sphere_->centre).norm() - sphere_->radius));
  }
  std::cout << "sphere: worst radial error " << worst << " mm\n";
  EXPECT_LT(worst, 0.3);  // a quarter of the coarsest spacing
  EXPECT_LT((registration::SurfaceCentroid(mesh) - sphere_->centre).norm(), 0.02);
  // Outward normals: a point just outside along a triangle's normal is farther from the centre.
  const auto& t = mesh.triangles.front();
  const Eigen::Vector3d a = mesh.vertices[t[0]], b = mesh.vertices[t[1]], c = mesh.vertices[t[2]];
  const Eigen::Vector3d normal = (b - a).cross(c - a).normalized();
  EXPECT_GT(((a + b + c) / 3 - sphere_->centre).dot(normal), 0);
}

TEST_F(SurfaceTest, SphereFromAThresholdLabelMapIsWithinOnePercent) {
  LabelMap labels = Threshold(*sphere_ct_, kInsideHu / 2, 1e9f);
  SurfaceOptions options;  // the defaults: windowed-sinc smoothing of the voxel staircase
  options.label_blur_sigma_mm = 0.0;
  const SurfaceMeasures measures = MeasureSurface(SurfaceFromLabels(labels, 1, options));
  std::cout << "sphere from labels: volume " << measures.volume_mm3 << " (" << sphere_->Volume()
            << "), area " << measures.area_mm2 << " (" << sphere_->Area() << ")\n";
  EXPECT_TRUE(measures.closed());
  EXPECT_NEAR(measures.volume_mm3, sphere_->Volume(), 0.01 * sphere_->Volume());
  EXPECT_NEAR(measures.area_mm2, sphere_->Area(), 0.01 * sphere_->Area());
}

TEST_F(SurfaceTest, TiltedRoundEndedCylinderHasTheAnalyticVolumeAndAreaAndItsAxis) {
  const Cylinder cylinder{GridCentre(*geometry_) + Eigen::Vector3d(-1, 2, 0),
                          Eigen::Vector3d(1, -1, 2).normalized(), 9.0, 30.0};
  const CtVolume ct = ShapeVolume(*geometry_, cylinder);
  const registration::TriangleMesh mesh = IsoSurface(ct, kInsideHu / 2, NoSmoothing());
  const SurfaceMeasures measures = MeasureSurface(mesh);
  std::cout << "cylinder: volume " << measures.volume_mm3 << " (" << cylinder.Volume() << "), area "
            << measures.area_mm2 << " (" << cylinder.Area() << ")\n";
  EXPECT_TRUE(measures.closed());
  EXPECT_NEAR(measures.volume_mm3, cylinder.Volume(), 0.01 * cylinder.Volume());
  EXPECT_NEAR(measures.area_mm2, cylinder.Area(), 0.01 * cylinder.Area());
  // The principal axis of the vertices is the cylinder's axis, in LPS.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& v : mesh.vertices) mean += v;
  mean /= static_cast<double>(mesh.vertices.size());
  Eigen::Matrix3d spread = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& v : mesh.vertices) spread += (v - mean) * (v - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(spread);
  // (vertex density varies over the surface: 1.5 degrees; a grid direction ignored is 25.)
  EXPECT_GT(std::abs(eigen.eigenvectors().col(2).dot(cylinder.axis)), std::cos(1.5 * kPi / 180));
  EXPECT_LT((registration::SurfaceCentroid(mesh) - cylinder.centre).norm(), 0.05);
}

TEST_F(SurfaceTest, DecimationAndSmoothingStayWithinHalfAMillimetreOfTheOriginal) {
  const registration::TriangleMesh original = IsoSurface(*sphere_ct_, kInsideHu / 2, NoSmoothing());
  const int target = static_cast<int>(original.triangles.size() / 5);
  const registration::TriangleMesh decimated = Decimate(original, target);
  const registration::TriangleMesh smoothed = SmoothSurface(decimated, 20, 0.1);
  const SurfaceMeasures measures = MeasureSurface(smoothed);
  EXPECT_LE(measures.triangles, static_cast<std::size_t>(target) + 2);
  EXPECT_GE(measures.triangles, static_cast<std::size_t>(target * 0.95));
  EXPECT_TRUE(measures.closed());
  const double decimated_distance = HausdorffDistance(original, decimated);
  const double smoothed_distance = HausdorffDistance(original, smoothed);
  std::cout << "Hausdorff: decimated to " << target << " triangles " << decimated_distance
            << " mm, then smoothed " << smoothed_distance << " mm\n";
  EXPECT_LT(decimated_distance, 0.5);
  EXPECT_LT(smoothed_distance, 0.5);
  // Windowed sinc does not shrink: the volume stays within 1 %.
  EXPECT_NEAR(measures.volume_mm3, sphere_->Volume(), 0.01 * sphere_->Volume());
}

TEST(SegmentationTest, RegionGrowingFollowsConnectionAndHolesAreFilled) {
  CtVolume ct;
  ct.geometry.size = {30, 30, 30};
  ct.hu.assign(ct.geometry.VoxelCount(), 0.f);
  // A hollow box (wall 2 voxels, cavity inside) and a separate bright bar.
  for (int k = 0; k < 30; ++k) {
    for (int j = 0; j < 30; ++j) {
      for (int i = 0; i < 30; ++i) {
        const bool in_box = i >= 3 && i <= 16 && j >= 3 && j <= 16 && k >= 3 && k <= 16;
        const bool in_cavity = i >= 5 && i <= 14 && j >= 5 && j <= 14 && k >= 5 && k <= 14;
        const bool in_bar = i >= 22 && i <= 25 && j >= 2 && j <= 27 && k >= 10 && k <= 12;
        if ((in_box && !in_cavity) || in_bar) ct.hu[ct.geometry.Offset(i, j, k)] = 800.f;
      }
    }
  }
  const std::size_t box_voxels = 14 * 14 * 14 - 10 * 10 * 10;
  LabelMap grown = RegionGrow(ct, {Eigen::Vector3d(3, 3, 3)}, 500, 2000);
  EXPECT_EQ(grown.Count(1), box_voxels);  // the bar is not connected
  EXPECT_EQ(FillHoles(grown, 1), 1000u);
  EXPECT_EQ(grown.Count(1), 14u * 14 * 14);

  LabelMap all = Threshold(ct, 500, 2000);
  EXPECT_EQ(all.Count(1), box_voxels + 4 * 26 * 3);
  const Components components = LabelComponents(all.geometry, all.labels);
  ASSERT_EQ(components.sizes.size(), 2u);
  EXPECT_EQ(components.sizes[0], box_voxels);
  KeepLargestComponent(all, 1);
  EXPECT_EQ(all.Count(1), box_voxels);

  // Manual corrections: paint a sphere, erase part of it again.
  LabelMap edited = grown;
  AddSphere(edited, Eigen::Vector3d(24, 24, 24), 3.0, 2);
  const std::size_t painted = edited.Count(2);
  EXPECT_GT(painted, 100u);  // 4/3 pi 27 = 113 voxel centres
  EXPECT_LT(painted, 130u);
  RemoveSphere(edited, Eigen::Vector3d(24, 24, 27), 1.5, 2);
  EXPECT_LT(edited.Count(2), painted);
  EXPECT_EQ(edited.Count(1), 14u * 14 * 14);
  RemoveRegion(edited, grown, 1);
  EXPECT_EQ(edited.Count(1), 0u);

  EXPECT_THROW(RegionGrow(ct, {Eigen::Vector3d(10, 10, 10)}, 500, 2000), RefusedInput)
      << "a seed in the cavity is outside the window";
  EXPECT_THROW(RegionGrow(ct, {Eigen::Vector3d(-5, 10, 10)}, 500, 2000), RefusedInput);
}

}  // namespace
}  // namespace ostnav::preop
