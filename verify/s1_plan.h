#pragma once
// The plan of an S1 accuracy-block session (seed system S1's protocol, issue 9): which holes the
// technician touches, in which order, and where on the block surface points are collected. The
// live wizard tells the user the next hole from it; the simulation scripts the stylus from it.
//
// Everything is in the block frame of preop/accuracy_block.h, which is the image frame of the
// verification (the block's design is its "pre-operative image").

#include "preop/accuracy_block.h"

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace ostnav::verify {

struct S1Plan {
  // 6 taper holes spread over the block (four corner regions at two heights, the middle and the
  // front centre), touched first for the paired-point registration.
  std::vector<int> fiducial_hole_ids;
  // 100 taper holes (none of the fiducials), spread evenly over the 9 regions: distance errors.
  std::vector<int> target_hole_ids;
  // 30 of the 40 through holes, spread evenly over the 8 regions that have them: angular errors.
  std::vector<int> axis_hole_ids;
};

// Deterministic for a block. Throws std::invalid_argument if the block has fewer holes than the
// plan needs (106 taper, 30 through).
S1Plan PlanS1Session(const preop::AccuracyBlock& block);

// The hole with this id; throws std::out_of_range naming the id if the block has none.
const preop::BlockHole& HoleById(const preop::AccuracyBlock& block, int id);

// A point of the block's surface where the stylus may collect, with the outward normal there.
struct SurfaceSample {
  Eigen::Vector3d point_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
};

// `count` points on the designed surface (block frame), seeded: 60 % on the plateau tops
// (at least 4 mm from every hole, 2 mm from every plateau edge, clear of the
// cranio-maxillofacial stand-in on region 5) and 40 % on the four outer side walls (2 to 3 mm
// clear of their edges). Tops fix height and tilt, the walls the position and turn in the
// plane, so a surface registration on them is constrained in every direction. Only faces whose
// design is exact are used: no rounded edge, no hole, no free-form model.
std::vector<SurfaceSample> BlockSurfaceSamples(const preop::AccuracyBlock& block, int count,
                                               std::uint32_t seed);

}  // namespace ostnav::verify
