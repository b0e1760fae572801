#pragma once
// Automatic correspondence for paired-point registration: which fixed fiducial (in the image) is
// each moving point (touched with the stylus) when the technician did not name them, as
// SlicerIGT's point matcher offers; and whether the answer is ambiguous, which it does not say.
//
// Rigid motions keep distances, so a moving point can only be paired with a fixed one whose
// distances to the already paired points agree within a tolerance. A depth-first search over
// these distance-consistent assignments (moving i -> distinct fixed j) visits only a handful of
// candidates for real fiducial layouts; each complete one is registered (registration/
// paired_point.h) and the lowest FRE wins. A runner-up almost as good means the layout is
// (nearly) symmetric: the match is then reported as ambiguous and must not be used blindly.

#include "registration/paired_point.h"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace ostnav::registration {

struct PointMatchOptions {
  // How much a pairwise distance may differ between the sets (FLE in both, twice, plus margin).
  double distance_tolerance_mm = 3.0;
  // The match is unambiguous when the runner-up's FRE exceeds both ambiguity_ratio times the
  // best FRE and the best FRE plus ambiguity_margin_mm.
  double ambiguity_ratio = 2.0;
  double ambiguity_margin_mm = 1.0;
  // Complete assignments registered at most (a guard against highly symmetric layouts).
  int max_candidates = 100000;
};

struct PointMatch {
  std::vector<int> fixed_index;  // for each moving point, the index of its fixed partner
  PairedPointResult registration;
  int candidates = 0;  // complete distance-consistent assignments tried
  // The second-best assignment and its FRE (+infinity and empty when there was only one).
  std::vector<int> runner_up_fixed_index;
  double runner_up_fre_mm = 0;
  bool ambiguous = false;
  std::string ambiguity;  // why it is ambiguous, for the technician; empty otherwise
};

// Throws RefusedInput for: fewer than 3 moving points, more moving than fixed points, non-finite
// coordinates, no distance-consistent assignment (say which moving point could not be placed:
// a point touched that is not a fiducial, or the wrong object), or more than max_candidates.
PointMatch MatchPoints(const std::vector<Eigen::Vector3d>& moving,
                       const std::vector<Eigen::Vector3d>& fixed,
                       const PointMatchOptions& options = {});

}  // namespace ostnav::registration
