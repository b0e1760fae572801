#include "registration/point_matcher.h"

#include "core/refused_input.h"

#include <cmath>
#include <limits>
#include <sstream>

namespace ostnav::registration {
namespace {

struct Search {
  const std::vector<Eigen::Vector3d>& moving;
  const std::vector<Eigen::Vector3d>& fixed;
  const PointMatchOptions& options;
  std::vector<int> assignment = {};
  std::vector<bool> used = {};
  int deepest = 0;  // the most moving points ever placed (for the refusal message)
  int candidates = 0;
  double best_fre = std::numeric_limits<double>::infinity();
  double runner_up_fre = std::numeric_limits<double>::infinity();
  std::vector<int> best = {};
  std::vector<int> runner_up = {};

  bool Consistent(std::size_t i, std::size_t j) const {
    for (std::size_t k = 0; k < i; ++k) {
      const double d_moving = (moving[i] - moving[k]).norm();
      const double d_fixed = (fixed[j] - fixed[static_cast<std::size_t>(assignment[k])]).norm();
      if (std::abs(d_moving - d_fixed) > options.distance_tolerance_mm) return false;
    }
    return true;
  }

  void Score() {
    ++candidates;
    if (candidates > options.max_candidates) {
      throw RefusedInput("point matching: more than " + std::to_string(options.max_candidates) +
                         " consistent assignments (a highly symmetric layout); name the points");
    }
    std::vector<Eigen::Vector3d> partners;
    for (int j : assignment) partners.push_back(fixed[static_cast<std::size_t>(j)]);
    double fre;
    try {
      fre = RegisterPairedPoints(moving, partners, {}, PairedPointOptions{false}).fre_mm;
    } catch (const RefusedInput&) {
      return;  // a degenerate pairing cannot be the answer
    }
    if (fre < best_fre) {
      runner_up_fre = best_fre;
      runner_up = best;
      best_fre = fre;
      best = assignment;
    } else if (fre < runner_up_fre) {
      runner_up_fre = fre;
      runner_up = assignment;
    }
  }

  void Place(std::size_t i) {
    if (i == moving.size()) {
      Score();
      return;
    }
    for (std::size_t j = 0; j < fixed.size(); ++j) {
      if (used[j] || !Consistent(i, j)) continue;
      used[j] = true;
      assignment[i] = static_cast<int>(j);
      deepest = std::max(deepest, static_cast<int>(i) + 1);
      Place(i + 1);
      used[j] = false;
    }
  }
};

void CheckFinite(const std::vector<Eigen::Vector3d>& points, const char* which) {
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) {
      throw RefusedInput(std::string("point matching: ") + which + " point " + std::to_string(i) +
                         " is not finite");
    }
  }
}

}  // namespace

PointMatch MatchPoints(const std::vector<Eigen::Vector3d>& moving,
                       const std::vector<Eigen::Vector3d>& fixed,
                       const PointMatchOptions& options) {
  if (moving.size() < 3) {
    throw RefusedInput("point matching: needs at least 3 points, got " +
                       std::to_string(moving.size()));
  }
  if (moving.size() > fixed.size()) {
    throw RefusedInput("point matching: " + std::to_string(moving.size()) +
                       " points collected but only " + std::to_string(fixed.size()) +
                       " fiducials defined");
  }
  CheckFinite(moving, "collected");
  CheckFinite(fixed, "fiducial");

  Search search{moving, fixed, options};
  search.assignment.assign(moving.size(), -1);
  search.used.assign(fixed.size(), false);
  search.Place(0);
  if (search.best.empty()) {
    std::ostringstream reason;
    reason << "point matching: no fiducial fits collected point " << search.deepest
           << " (its distances to the points before it match no fiducial's within "
           << options.distance_tolerance_mm << " mm): was it touched on a fiducial of this image?";
    throw RefusedInput(reason.str());
  }

  PointMatch match;
  match.fixed_index = search.best;
  std::vector<Eigen::Vector3d> partners;
  for (int j : match.fixed_index) partners.push_back(fixed[static_cast<std::size_t>(j)]);
  match.registration = RegisterPairedPoints(moving, partners);
  match.candidates = search.candidates;
  match.runner_up_fixed_index = search.runner_up;
  match.runner_up_fre_mm = search.runner_up_fre;
  const double best = search.best_fre;
  if (!search.runner_up.empty() && (search.runner_up_fre <= options.ambiguity_ratio * best ||
                                    search.runner_up_fre <= best + options.ambiguity_margin_mm)) {
    match.ambiguous = true;
    std::ostringstream why;
    why.precision(3);
    why << "another pairing fits almost as well (FRE " << search.runner_up_fre << " mm against "
        << best << " mm): the fiducial layout is nearly symmetric; name the points or add one";
    match.ambiguity = why.str();
  }
  return match;
}

}  // namespace ostnav::registration
