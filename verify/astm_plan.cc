#include "verify/astm_plan.h"

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <string>

namespace ostnav::verify {
namespace {

bool Contains(const std::vector<int>& ids, int id) {
  return std::find(ids.begin(), ids.end(), id) != ids.end();
}

// The usable taper hole nearest to a place (x, y) of the block, optionally only in one region.
const preop::BlockHole* Nearest(const preop::AccuracyBlock& block, const Eigen::Vector2d& place,
                                const std::vector<int>& excluded, int region = 0) {
  const preop::BlockHole* nearest = nullptr;
  double best = std::numeric_limits<double>::infinity();
  for (const preop::BlockHole& hole : block.holes) {
    if (hole.kind != preop::HoleKind::kTaper || Contains(excluded, hole.id)) continue;
    if (region != 0 && hole.region != region) continue;
    const double d = (hole.position_mm.head<2>() - place).norm();
    if (d < best) best = d, nearest = &hole;
  }
  return nearest;
}

}  // namespace

AstmPlan PlanAstmSession(const preop::AccuracyBlock& block, const S1Plan& s1) {
  AstmPlan plan;
  std::vector<int> excluded = s1.fiducial_hole_ids;
  // Regions are 60 x 50 mm: region r spans column (r-1)%3 and row (r-1)/3.
  for (int region = 1; region <= 9; ++region) {
    const double x0 = 60.0 * ((region - 1) % 3), y0 = 50.0 * ((region - 1) / 3);
    for (const Eigen::Vector2d& corner :
         {Eigen::Vector2d(x0, y0), Eigen::Vector2d(x0 + 60, y0 + 50)}) {
      const preop::BlockHole* hole = Nearest(block, corner, excluded, region);
      if (hole == nullptr) {
        std::string message = "the accuracy block has fewer than 2 usable taper holes in region ";
        message += std::to_string(region);
        throw std::invalid_argument(message);
      }
      plan.point_hole_ids.push_back(hole->id);
      excluded.push_back(hole->id);
    }
  }
  const preop::BlockHole* centre = Nearest(block, {90, 50}, excluded, 2);
  const preop::BlockHole* side = Nearest(block, {90, 125}, excluded, 8);
  if (centre == nullptr || side == nullptr) {
    throw std::invalid_argument("the accuracy block has no free taper hole in regions 2 and 8");
  }
  plan.repeatability_hole_id = centre->id;
  plan.orientation_hole_id = side->id;
  return plan;
}

}  // namespace ostnav::verify
