#include "tests/support/test_surfaces.h"

#include <vtkCellArray.h>
#include <vtkFlyingEdges3D.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkQuadricDecimation.h>
#include <vtkTriangleFilter.h>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace ostnav::registration {
namespace {

double Gaussian2(double u, double v, double sigma) {
  return std::exp(-(u * u + v * v) / (2 * sigma * sigma));
}

// Approximately the signed distance (mm, positive outside) to the head surface.
double HeadFunction(double x, double y, double z) {
  constexpr double a = 75, b = 95, c = 115;  // half-axes of the skull ellipsoid
  const double ellipsoid =
      (std::sqrt((x / a) * (x / a) + (y / b) * (y / b) + (z / c) * (z / c)) - 1.0) * 90.0;
  if (std::abs(ellipsoid) > 40) return ellipsoid;  // the features below are at most ~30 mm
  const double front = std::pow(std::clamp(y / b, 0.0, 1.0), 3);  // facial features only in front
  const double nose =
      20 * std::exp(-x * x / (2 * 9.0 * 9.0) - (z + 10) * (z + 10) / (2 * 20.0 * 20.0));
  const double brow =
      6 * std::exp(-(z - 35) * (z - 35) / (2 * 7.0 * 7.0) - x * x / (2 * 40.0 * 40.0));
  const double eyes = -7 * (Gaussian2(x - 32, z - 20, 11) + Gaussian2(x + 32, z - 20, 11));
  const double chin =
      8 * std::exp(-x * x / (2 * 15.0 * 15.0) - (z + 75) * (z + 75) / (2 * 12.0 * 12.0));
  const double bumps = 2.5 * std::sin(x / 23) * std::sin(y / 31 + 0.7) * std::sin(z / 19 + 1.3);
  return ellipsoid - front * (nose + brow + eyes + chin) - bumps;
}

TriangleMesh FromPolyData(vtkPolyData* poly_data) {
  TriangleMesh mesh;
  vtkPoints* points = poly_data->GetPoints();
  mesh.vertices.resize(static_cast<size_t>(points->GetNumberOfPoints()));
  for (vtkIdType i = 0; i < points->GetNumberOfPoints(); ++i) {
    double xyz[3];
    points->GetPoint(i, xyz);
    mesh.vertices[static_cast<size_t>(i)] = Eigen::Vector3d(xyz[0], xyz[1], xyz[2]);
  }
  vtkCellArray* polys = poly_data->GetPolys();
  vtkIdType n_ids = 0;
  const vtkIdType* ids = nullptr;
  for (polys->InitTraversal(); polys->GetNextCell(n_ids, ids);) {
    if (n_ids != 3) continue;
    mesh.triangles.push_back(
        {static_cast<int>(ids[0]), static_cast<int>(ids[1]), static_cast<int>(ids[2])});
  }
  return mesh;
}

bool OnFace(const Eigen::Vector3d& centroid) {
  return centroid.y() > 40 && centroid.z() > -90;
}

Eigen::Vector3d RandomUnitVector(std::mt19937& rng) {
  std::normal_distribution<double> normal(0, 1);
  Eigen::Vector3d v;
  do {
    v = Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
  } while (v.norm() < 1e-6);
  return v.normalized();
}

}  // namespace

TriangleMesh MakeHeadSurface(int target_triangles) {
  // A 1.2 mm grid gives about 290k triangles before decimation.
  constexpr double spacing = 1.2;
  const double origin[3] = {-100, -120, -135};
  const int dims[3] = {static_cast<int>(200 / spacing) + 1, static_cast<int>(255 / spacing) + 1,
                       static_cast<int>(270 / spacing) + 1};
  vtkNew<vtkImageData> image;
  image->SetDimensions(dims[0], dims[1], dims[2]);
  image->SetSpacing(spacing, spacing, spacing);
  image->SetOrigin(origin[0], origin[1], origin[2]);
  image->AllocateScalars(VTK_FLOAT, 1);
  auto* values = static_cast<float*>(image->GetScalarPointer());
  for (int k = 0; k < dims[2]; ++k) {
    for (int j = 0; j < dims[1]; ++j) {
      for (int i = 0; i < dims[0]; ++i) {
        *values++ = static_cast<float>(HeadFunction(
            origin[0] + i * spacing, origin[1] + j * spacing, origin[2] + k * spacing));
      }
    }
  }
  vtkNew<vtkFlyingEdges3D> contour;
  contour->SetInputData(image);
  contour->SetValue(0, 0.0);
  contour->ComputeNormalsOff();
  contour->ComputeGradientsOff();
  contour->ComputeScalarsOff();
  contour->Update();
  vtkNew<vtkTriangleFilter> triangles;
  triangles->SetInputConnection(contour->GetOutputPort());
  triangles->Update();
  const double n_contour = static_cast<double>(triangles->GetOutput()->GetNumberOfPolys());
  if (n_contour <= target_triangles) return FromPolyData(triangles->GetOutput());

  vtkNew<vtkQuadricDecimation> decimate;
  decimate->SetInputConnection(triangles->GetOutputPort());
  decimate->SetTargetReduction(1.0 - target_triangles / n_contour);
  decimate->Update();
  return FromPolyData(decimate->GetOutput());
}

TriangleMesh MakeFlatSquare(double size_mm, int n) {
  TriangleMesh mesh;
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) {
      mesh.vertices.emplace_back(size_mm * (static_cast<double>(i) / n - 0.5),
                                 size_mm * (static_cast<double>(j) / n - 0.5), 0.0);
    }
  }
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const int v = j * (n + 1) + i;
      mesh.triangles.push_back({v, v + 1, v + n + 2});
      mesh.triangles.push_back({v, v + n + 2, v + n + 1});
    }
  }
  return mesh;
}

TriangleMesh MakeCylinder(double radius_mm, double height_mm, int segments, int rings) {
  TriangleMesh mesh;
  for (int r = 0; r <= rings; ++r) {
    const double z = height_mm * (static_cast<double>(r) / rings - 0.5);
    for (int s = 0; s < segments; ++s) {
      const double angle = 2 * std::numbers::pi * s / segments;
      mesh.vertices.emplace_back(radius_mm * std::cos(angle), radius_mm * std::sin(angle), z);
    }
  }
  for (int r = 0; r < rings; ++r) {
    for (int s = 0; s < segments; ++s) {
      const int v00 = r * segments + s;
      const int v01 = r * segments + (s + 1) % segments;
      mesh.triangles.push_back({v00, v01, v01 + segments});
      mesh.triangles.push_back({v00, v01 + segments, v00 + segments});
    }
  }
  return mesh;
}

std::vector<Eigen::Vector3d> SampleSurface(const TriangleMesh& mesh, int count, std::mt19937& rng,
                                           bool (*keep)(const Eigen::Vector3d& centroid)) {
  std::vector<double> areas(mesh.triangles.size(), 0.0);
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& [a, b, c] = mesh.triangles[t];
    const Eigen::Vector3d centroid =
        (mesh.vertices[static_cast<size_t>(a)] + mesh.vertices[static_cast<size_t>(b)] +
         mesh.vertices[static_cast<size_t>(c)]) /
        3.0;
    if (!keep || keep(centroid)) areas[t] = TriangleArea(mesh, static_cast<int>(t));
  }
  std::discrete_distribution<size_t> pick(areas.begin(), areas.end());
  std::uniform_real_distribution<double> unit(0, 1);
  std::vector<Eigen::Vector3d> points;
  points.reserve(static_cast<size_t>(count));
  for (int i = 0; i < count; ++i) {
    const auto& [a, b, c] = mesh.triangles[pick(rng)];
    // Uniform on the triangle: sqrt of the first variate (Osada et al. 2002).
    const double r1 = std::sqrt(unit(rng));
    const double r2 = unit(rng);
    points.push_back((1 - r1) * mesh.vertices[static_cast<size_t>(a)] +
                     r1 * (1 - r2) * mesh.vertices[static_cast<size_t>(b)] +
                     r1 * r2 * mesh.vertices[static_cast<size_t>(c)]);
  }
  return points;
}

CollectedPoints SampleFacePoints(const TriangleMesh& head, int count, double noise_sigma_mm,
                                 double outlier_fraction, std::uint32_t seed) {
  std::mt19937 rng(seed);
  CollectedPoints collected;
  collected.points = SampleSurface(head, count, rng, &OnFace);
  collected.outlier.assign(static_cast<size_t>(count), false);

  std::vector<int> order(static_cast<size_t>(count));
  for (int i = 0; i < count; ++i) order[static_cast<size_t>(i)] = i;
  std::shuffle(order.begin(), order.end(), rng);
  const int n_outliers = static_cast<int>(std::lround(outlier_fraction * count));
  for (int k = 0; k < n_outliers; ++k)
    collected.outlier[static_cast<size_t>(order[static_cast<size_t>(k)])] = true;

  // Outward normal direction of the head at a face point: the gradient of the implicit function.
  auto outward = [](const Eigen::Vector3d& p) {
    constexpr double h = 0.01;
    const Eigen::Vector3d gradient(
        HeadFunction(p.x() + h, p.y(), p.z()) - HeadFunction(p.x() - h, p.y(), p.z()),
        HeadFunction(p.x(), p.y() + h, p.z()) - HeadFunction(p.x(), p.y() - h, p.z()),
        HeadFunction(p.x(), p.y(), p.z() + h) - HeadFunction(p.x(), p.y(), p.z() - h));
    return Eigen::Vector3d(gradient.normalized());
  };
  std::normal_distribution<double> noise(0, noise_sigma_mm);
  std::uniform_real_distribution<double> offset(3, 20);
  std::bernoulli_distribution inward(0.5);
  for (int i = 0; i < count; ++i) {
    Eigen::Vector3d& p = collected.points[static_cast<size_t>(i)];
    if (collected.outlier[static_cast<size_t>(i)]) {
      p += (inward(rng) ? -1.0 : 1.0) * offset(rng) * outward(p);
    } else {
      p += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    }
  }
  return collected;
}

Rigid3 RandomMotion(double angle_rad, double distance_mm, const Eigen::Vector3d& center,
                    std::mt19937& rng) {
  const Eigen::Vector3d axis = RandomUnitVector(rng);
  const Eigen::Vector3d direction = RandomUnitVector(rng);
  Rigid3 motion = Rigid3::Identity();
  motion.linear() = Eigen::AngleAxisd(angle_rad, axis).toRotationMatrix();
  motion.translation() = center - motion.linear() * center + distance_mm * direction;
  return motion;
}

}  // namespace ostnav::registration
