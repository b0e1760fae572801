#include "preop/accuracy_block.h"

#include "core/rigid_transform.h"
#include "preop/vtk_mesh.h"

#include <nlohmann/json.hpp>

#include <vtkFloatArray.h>
#include <vtkFlyingEdges3D.h>
#include <vtkImageData.h>
#include <vtkPointData.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

namespace ostnav::preop {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRegionX = 60, kRegionY = 50;
constexpr double kHeights[9] = {20, 26, 32, 26, 20, 26, 32, 26, 20};
constexpr double kTaperDiameter = 5.0, kTaperDepth = 3.0, kThroughDiameter = 4.2;

// The cranio-maxillofacial stand-in on region 5: a dome and a nose (ellipsoids).
struct Ellipsoid {
  Eigen::Vector3d centre;
  Eigen::Vector3d radii;
  double Distance(const Eigen::Vector3d& p) const {  // zero on the surface, negative inside
    return ((p - centre).cwiseQuotient(radii).norm() - 1.0) * radii.minCoeff();
  }
};
const Ellipsoid kDome{{90, 75, 20}, {18, 14, 16}};
const Ellipsoid kNose{{90, 62, 27}, {3.5, 5, 6}};

double Uniform(std::mt19937& random) {
  return (static_cast<double>(random()) + 0.5) / 4294967296.0;
}

double BoxDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& low,
                   const Eigen::Vector3d& high) {
  const Eigen::Vector3d centre = (low + high) / 2, half = (high - low) / 2;
  const Eigen::Vector3d q = (p - centre).cwiseAbs() - half;
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}

// Signed distance to a hole's empty space (negative inside the hole), extended 1 mm above the
// surface so that it opens cleanly.
double HoleDistance(const BlockHole& hole, double half_angle, const Eigen::Vector3d& p) {
  const Eigen::Vector3d d = p - hole.position_mm;
  const double t = d.dot(hole.axis);
  const double radial = (d - t * hole.axis).norm();
  if (hole.kind == HoleKind::kTaper) {
    const double cone = radial * std::cos(half_angle) - t * std::sin(half_angle);
    return std::max(cone, t - (hole.depth_mm + 1.0));
  }
  const double wall = radial - hole.diameter_mm / 2;
  return std::max(wall, std::max(t - 1.0, -(hole.depth_mm + 1.0) - t));
}

}  // namespace

const char* ToString(HoleKind kind) {
  return kind == HoleKind::kTaper ? "taper" : "through";
}

AccuracyBlock DesignAccuracyBlock(std::uint32_t seed) {
  AccuracyBlock block;
  block.seed = seed;
  block.plateau_heights_mm.assign(std::begin(kHeights), std::end(kHeights));
  block.size_mm.z() = *std::max_element(std::begin(kHeights), std::end(kHeights));
  block.taper_half_angle_rad = std::atan2(kTaperDiameter / 2, kTaperDepth);
  std::mt19937 random(seed);
  const auto jitter = [&](double amplitude) { return (Uniform(random) - 0.5) * 2 * amplitude; };

  std::vector<BlockHole> taper, through;
  for (int region = 1; region <= 9; ++region) {
    const double x0 = ((region - 1) % 3) * kRegionX, y0 = ((region - 1) / 3) * kRegionY;
    const double top = kHeights[region - 1];
    if (region == 5) {
      for (int n = 0; n < 15; ++n) {
        const double angle = 2 * kPi * n / 15;
        BlockHole hole;
        hole.region = region;
        hole.position_mm = {90 + 26 * std::cos(angle), 75 + 21.5 * std::sin(angle),
                            top - kTaperDepth};
        taper.push_back(hole);
      }
      continue;
    }
    for (int row = 0; row < 4; ++row) {
      for (int column = 0; column < 5; ++column) {
        BlockHole hole;
        hole.region = region;
        hole.position_mm = {x0 + 8 + 11 * column + jitter(0.8), y0 + 6 + 9 * row + jitter(0.8),
                            top - kTaperDepth};
        taper.push_back(hole);
      }
    }
    for (int column = 0; column < 5; ++column) {
      BlockHole hole;
      hole.region = region;
      hole.kind = HoleKind::kThrough;
      hole.diameter_mm = kThroughDiameter;
      // Tilted 0..15 degrees, leaning so that the hole runs down towards the taper grid (-y).
      const double tilt = Uniform(random) * 15 * kPi / 180;
      const double azimuth = (90 + jitter(20)) * kPi / 180;
      hole.axis = {std::sin(tilt) * std::cos(azimuth), std::sin(tilt) * std::sin(azimuth),
                   std::cos(tilt)};
      hole.position_mm = {x0 + 8 + 11 * column + jitter(0.8), y0 + 43, top};
      hole.depth_mm = top / std::cos(tilt);
      through.push_back(hole);
    }
  }
  for (BlockHole& hole : taper) {
    hole.kind = HoleKind::kTaper;
    hole.diameter_mm = kTaperDiameter;
    hole.depth_mm = kTaperDepth;
    hole.axis = Eigen::Vector3d::UnitZ();
  }
  block.holes = taper;
  block.holes.insert(block.holes.end(), through.begin(), through.end());
  for (std::size_t n = 0; n < block.holes.size(); ++n) block.holes[n].id = static_cast<int>(n) + 1;
  return block;
}

registration::TriangleMesh AccuracyBlockMesh(const AccuracyBlock& block, double voxel_mm) {
  if (!(voxel_mm >= 0.05 && voxel_mm <= 2.0)) {
    throw std::invalid_argument("the block's voxel must be 0.05 to 2 mm");
  }
  // The grid is offset by a fraction of a voxel so that no flat face lies on grid points.
  const Eigen::Vector3d low(-2 - 0.37 * voxel_mm, -2 - 0.37 * voxel_mm, -2 - 0.37 * voxel_mm);
  const Eigen::Vector3d high(block.size_mm.x() + 2, block.size_mm.y() + 2,
                             std::max(block.size_mm.z(), kDome.centre.z() + kDome.radii.z()) + 2);
  Eigen::Vector3i size;
  for (int a = 0; a < 3; ++a)
    size[a] = static_cast<int>(std::ceil((high[a] - low[a]) / voxel_mm)) + 1;

  // Holes bucketed by 5 mm cells of the footprint, each hole in every cell its extent touches.
  constexpr double kCell = 5.0;
  const int cells_x = static_cast<int>(std::ceil((high.x() - low.x()) / kCell)) + 1;
  const int cells_y = static_cast<int>(std::ceil((high.y() - low.y()) / kCell)) + 1;
  std::vector<std::vector<const BlockHole*>> cells(static_cast<std::size_t>(cells_x * cells_y));
  for (const BlockHole& hole : block.holes) {
    const Eigen::Vector3d bottom = hole.position_mm - hole.axis * (hole.depth_mm + 1);
    const Eigen::Vector3d top = hole.position_mm + hole.axis * (hole.depth_mm + 1);
    const double reach = hole.diameter_mm + 1;
    const int x_from = static_cast<int>((std::min(bottom.x(), top.x()) - reach - low.x()) / kCell);
    const int x_to = static_cast<int>((std::max(bottom.x(), top.x()) + reach - low.x()) / kCell);
    const int y_from = static_cast<int>((std::min(bottom.y(), top.y()) - reach - low.y()) / kCell);
    const int y_to = static_cast<int>((std::max(bottom.y(), top.y()) + reach - low.y()) / kCell);
    for (int cy = std::max(0, y_from); cy <= std::min(cells_y - 1, y_to); ++cy) {
      for (int cx = std::max(0, x_from); cx <= std::min(cells_x - 1, x_to); ++cx) {
        cells[static_cast<std::size_t>(cx + cells_x * cy)].push_back(&hole);
      }
    }
  }

  vtkNew<vtkFloatArray> distances;
  distances->SetNumberOfTuples(static_cast<vtkIdType>(size.cast<long>().prod()));
  float* out = distances->GetPointer(0);
  for (int k = 0; k < size.z(); ++k) {
    for (int j = 0; j < size.y(); ++j) {
      for (int i = 0; i < size.x(); ++i) {
        const Eigen::Vector3d p = low + voxel_mm * Eigen::Vector3d(i, j, k);
        double solid = std::min(kDome.Distance(p), kNose.Distance(p));
        for (int region = 1; region <= 9; ++region) {
          const double x0 = ((region - 1) % 3) * kRegionX, y0 = ((region - 1) / 3) * kRegionY;
          solid = std::min(
              solid,
              BoxDistance(p, {x0, y0, 0}, {x0 + kRegionX, y0 + kRegionY, kHeights[region - 1]}));
        }
        const int cx = static_cast<int>((p.x() - low.x()) / kCell);
        const int cy = static_cast<int>((p.y() - low.y()) / kCell);
        for (const BlockHole* hole : cells[static_cast<std::size_t>(cx + cells_x * cy)]) {
          solid = std::max(solid, -HoleDistance(*hole, block.taper_half_angle_rad, p));
        }
        *out++ = static_cast<float>(solid);
      }
    }
  }
  vtkNew<vtkImageData> image;
  image->SetDimensions(size.x(), size.y(), size.z());
  image->SetSpacing(voxel_mm, voxel_mm, voxel_mm);
  image->SetOrigin(low.x(), low.y(), low.z());
  image->GetPointData()->SetScalars(distances);
  vtkNew<vtkFlyingEdges3D> contour;
  contour->SetInputData(image);
  contour->SetValue(0, 0.0);
  contour->ComputeNormalsOff();
  contour->ComputeGradientsOff();
  contour->ComputeScalarsOff();
  contour->Update();
  registration::TriangleMesh mesh = FromPolyData(contour->GetOutput());
  // Outward winding: the enclosed volume is positive.
  double six_volume = 0;
  for (const auto& t : mesh.triangles) {
    six_volume += mesh.vertices[t[0]].dot(mesh.vertices[t[1]].cross(mesh.vertices[t[2]]));
  }
  if (six_volume < 0) {
    for (auto& t : mesh.triangles) std::swap(t[1], t[2]);
  }
  return mesh;
}

std::string HoleTableCsv(const AccuracyBlock& block) {
  std::string csv = "id,region,kind,x_mm,y_mm,z_mm,axis_x,axis_y,axis_z,diameter_mm,depth_mm\n";
  for (const BlockHole& h : block.holes) {
    csv += std::to_string(h.id);
    csv += ',';
    csv += std::to_string(h.region);
    csv += ',';
    csv += ToString(h.kind);
    for (double v : {h.position_mm.x(), h.position_mm.y(), h.position_mm.z(), h.axis.x(),
                     h.axis.y(), h.axis.z(), h.diameter_mm, h.depth_mm}) {
      csv += ',';
      csv += FormatShortest(v);
    }
    csv += '\n';
  }
  return csv;
}

std::string HoleTableJson(const AccuracyBlock& block) {
  using Json = nlohmann::ordered_json;
  Json json;
  json["format"] = "ostnav-accuracy-block";
  json["version"] = 1;
  json["frame"] = "Block";
  json["units"] = "mm";
  json["generator"] = "ostnav-preop make-accuracy-block";
  json["seed"] = block.seed;
  json["footprint_mm"] = {block.size_mm.x(), block.size_mm.y()};
  json["plateau_heights_mm"] = block.plateau_heights_mm;
  json["taper_half_angle_deg"] = DegreesFromRadians(block.taper_half_angle_rad);
  json["definitions"] = {
      {"taper", "position: apex of the cone (bottom of the hole); axis: from the apex out"},
      {"through", "position: where the axis crosses the plateau; axis: out of the top"}};
  Json holes = Json::array();
  for (const BlockHole& h : block.holes) {
    holes.push_back({{"id", h.id},
                     {"region", h.region},
                     {"kind", ToString(h.kind)},
                     {"position_mm", {h.position_mm.x(), h.position_mm.y(), h.position_mm.z()}},
                     {"axis", {h.axis.x(), h.axis.y(), h.axis.z()}},
                     {"diameter_mm", h.diameter_mm},
                     {"depth_mm", h.depth_mm}});
  }
  json["holes"] = holes;
  return json.dump(1) + "\n";
}

}  // namespace ostnav::preop
