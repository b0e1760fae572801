#pragma once
// The plan of an ASTM F2554 session on the accuracy block (the standard practice for the
// positional accuracy of computer-assisted surgical systems, which PLUS's AstmPhantomTest
// configurations follow): which holes are touched, how often, and where the phantom stands.
//
// The block with its patient reference mounted on it is the phantom: the reference is rigid on
// the block, so one calibration and one registration serve every placement. At each placement of
// the phantom in the tracker's measurement volume the technician
//  1. touches every single-point hole once per round, for `point_rounds` rounds (the stylus is
//     lifted between touches): single-point accuracy and point-to-point distances;
//  2. touches the repeatability hole `repeatability_touches` times, lifting the stylus between
//     touches: repeatability of one point;
//  3. holds the stylus in the orientation hole at every tilt of `orientation_tilts_deg` (from
//     the hole's axis, through the stylus's visible range) towards `orientation_azimuths`
//     directions around the axis, a moment each: sensitivity to pointer orientation.
// Everything is in the block frame of preop/accuracy_block.h.

#include "preop/accuracy_block.h"
#include "verify/s1_plan.h"

#include <string>
#include <vector>

namespace ostnav::verify {

struct AstmPlan {
  // Where the phantom stands in the measurement volume, in the order they are measured: the
  // live wizard tells the technician, the simulation places the block.
  std::vector<std::string> placements = {"centre", "near, left", "far, right"};
  // 2 taper holes per region (18), none of the S1 fiducials; both corners of each region where
  // it can, so the distances span the block.
  std::vector<int> point_hole_ids;
  int point_rounds = 3;
  int repeatability_hole_id = 0;  // the taper hole nearest the block's centre outside region 5
  int repeatability_touches = 10;
  int orientation_hole_id = 0;  // a taper hole near the middle of region 8
  std::vector<double> orientation_tilts_deg = {0, 10, 20, 30, 40};
  int orientation_azimuths = 4;  // directions evenly around the axis (one hold at tilt 0)
};

// Deterministic for a block; avoids the fiducial holes of `s1`. Throws std::invalid_argument if
// a region has fewer than 2 usable taper holes.
AstmPlan PlanAstmSession(const preop::AccuracyBlock& block, const S1Plan& s1);

}  // namespace ostnav::verify
