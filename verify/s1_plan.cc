#include "verify/s1_plan.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

namespace ostnav::verify {
namespace {

constexpr double kRegionX = 60, kRegionY = 50;  // the 3 x 3 grid of preop/accuracy_block.h
constexpr int kFiducials = 6, kTargets = 100, kAxes = 30;

// `count` ids spread evenly through `ids` (which keeps its order: region by region).
std::vector<int> SpreadEvenly(const std::vector<int>& ids, int count) {
  std::vector<int> chosen;
  for (int k = 0; k < count; ++k) {
    chosen.push_back(ids[static_cast<std::size_t>(k) * ids.size() / count]);
  }
  return chosen;
}

int RegionAt(double x, double y) {
  const int column = std::clamp(static_cast<int>(x / kRegionX), 0, 2);
  const int row = std::clamp(static_cast<int>(y / kRegionY), 0, 2);
  return 1 + column + 3 * row;
}

// Distance from (x, y) to the nearest edge of the region it lies in.
double DistanceToRegionEdge(double x, double y) {
  const double in_x = std::fmod(x, kRegionX), in_y = std::fmod(y, kRegionY);
  return std::min({in_x, kRegionX - in_x, in_y, kRegionY - in_y});
}

bool ClearOfHoles(const preop::AccuracyBlock& block, double x, double y) {
  for (const preop::BlockHole& hole : block.holes) {
    if (std::hypot(hole.position_mm.x() - x, hole.position_mm.y() - y) < 4.0) return false;
  }
  return true;
}

// The cranio-maxillofacial stand-in (dome and nose, about 36 x 32 mm around (90, 75) on region
// 5), with a margin: its surface is free-form and its foot is rounded in the mesh.
bool ClearOfModel(double x, double y) {
  const double u = (x - 90) / 22, v = (y - 73) / 20;
  return u * u + v * v >= 1;
}

}  // namespace

const preop::BlockHole& HoleById(const preop::AccuracyBlock& block, int id) {
  for (const preop::BlockHole& hole : block.holes) {
    if (hole.id == id) return hole;
  }
  std::string message = "the accuracy block has no hole ";
  message += std::to_string(id);
  throw std::out_of_range(message);
}

S1Plan PlanS1Session(const preop::AccuracyBlock& block) {
  std::vector<const preop::BlockHole*> taper;
  std::vector<int> through;
  for (const preop::BlockHole& hole : block.holes) {
    if (hole.kind == preop::HoleKind::kTaper) taper.push_back(&hole);
    if (hole.kind == preop::HoleKind::kThrough) through.push_back(hole.id);
  }
  if (taper.size() < kFiducials + kTargets || through.size() < kAxes) {
    throw std::invalid_argument("the accuracy block has too few holes for the S1 protocol");
  }
  S1Plan plan;
  // The taper hole nearest to each of these places: four corners (heights 20 and 32 mm), the
  // ring around the model on region 5 and the front centre of region 2.
  const Eigen::Vector2d places[kFiducials] = {{5, 5},     {175, 5},  {5, 145},
                                              {175, 145}, {116, 75}, {90, 40}};
  for (const Eigen::Vector2d& place : places) {
    const preop::BlockHole* nearest = nullptr;
    double best = std::numeric_limits<double>::infinity();
    for (const preop::BlockHole* hole : taper) {
      const double d = (hole->position_mm.head<2>() - place).norm();
      if (d < best) best = d, nearest = hole;
    }
    plan.fiducial_hole_ids.push_back(nearest->id);
  }
  std::vector<int> others;
  for (const preop::BlockHole* hole : taper) {
    if (std::find(plan.fiducial_hole_ids.begin(), plan.fiducial_hole_ids.end(), hole->id) ==
        plan.fiducial_hole_ids.end()) {
      others.push_back(hole->id);
    }
  }
  plan.target_hole_ids = SpreadEvenly(others, kTargets);
  plan.axis_hole_ids = SpreadEvenly(through, kAxes);
  return plan;
}

std::vector<SurfaceSample> BlockSurfaceSamples(const preop::AccuracyBlock& block, int count,
                                               std::uint32_t seed) {
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double size_x = block.size_mm.x(), size_y = block.size_mm.y();
  std::vector<SurfaceSample> samples;
  // Bounded: rejection sampling keeps well over half of the tries on this block.
  for (int tries = 0; static_cast<int>(samples.size()) < count && tries < 100 * count; ++tries) {
    SurfaceSample s;
    // Three of every five on the plateau tops, the others on the walls.
    if (samples.size() % 5 < 3) {
      const double x = unit(random) * size_x, y = unit(random) * size_y;
      if (DistanceToRegionEdge(x, y) < 2 || !ClearOfHoles(block, x, y)) continue;
      if (RegionAt(x, y) == 5 && !ClearOfModel(x, y)) continue;
      s.point_mm = {x, y, block.PlateauHeight(RegionAt(x, y))};
      s.normal = Eigen::Vector3d::UnitZ();
    } else {
      // A side wall, chosen in proportion to its length, then a point along it.
      const double along = unit(random) * 2 * (size_x + size_y);
      double x = 0, y = 0;
      if (along < size_x) {
        x = along, y = 0, s.normal = -Eigen::Vector3d::UnitY();
      } else if (along < 2 * size_x) {
        x = along - size_x, y = size_y, s.normal = Eigen::Vector3d::UnitY();
      } else if (along < 2 * size_x + size_y) {
        x = 0, y = along - 2 * size_x, s.normal = -Eigen::Vector3d::UnitX();
      } else {
        x = size_x, y = along - 2 * size_x - size_y, s.normal = Eigen::Vector3d::UnitX();
      }
      // Clear of the vertical edges where the wall's height changes, and of the block corners.
      const double along_wall = s.normal.x() != 0 ? y : x;
      const double period = s.normal.x() != 0 ? kRegionY : kRegionX;
      const double in_region = std::fmod(along_wall, period);
      if (in_region < 3 || in_region > period - 3) continue;
      const double height =
          block.PlateauHeight(RegionAt(std::min(x, size_x - 1e-6), std::min(y, size_y - 1e-6)));
      const double z = 3 + unit(random) * (height - 6);
      s.point_mm = {x, y, z};
    }
    samples.push_back(s);
  }
  if (static_cast<int>(samples.size()) < count) {
    throw std::invalid_argument("the accuracy block leaves too little clear surface to sample");
  }
  return samples;
}

}  // namespace ostnav::verify
