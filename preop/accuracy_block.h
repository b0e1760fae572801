#pragma once
// The accuracy verification block of seed system S1, generated from its description: a base
// with 175 taper holes (5 mm) for distance errors and 40 through holes (4.2 mm) for angular
// errors, grouped in 9 regions, and a stand-in for the printed cranio-maxillofacial model.
//
// The block frame ("Block" in transform names, mm): origin at a corner of the base, x along its
// 180 mm side, y along its 150 mm side, z up out of the top; the bottom face is z = 0.
// - The base is a 3 x 3 grid of regions, each a 60 x 50 mm plateau at its own height (20 to
//   32 mm), so the holes spread in depth as well. Region r = 1 + column + 3 * row (column along
//   x, row along y), so region 1 is at the origin and region 5 in the middle.
// - Regions other than 5: 20 taper holes in a 5 x 4 grid (11 x 9 mm pitch, seeded jitter up to
//   0.8 mm) and a row of 5 through holes, each tilted by 0 to 15 degrees.
// - Region 5 carries the cranio-maxillofacial stand-in (a dome with a nose) and 15 taper holes on
//   a ring around it, no through holes: 8 x 20 + 15 = 175 taper holes, 8 x 5 = 40 through holes.
// - A taper hole is a cone: 5 mm across at the surface, 3 mm deep. Its position is the apex of
//   the cone (the bottom of the hole), its axis the unit vector from the apex out of the hole. A
//   probe with a ball tip of radius r seated in it has the ball's centre at position +
//   axis * r / sin(half angle).
// - A through hole is a 4.2 mm cylinder from the plateau to the bottom face. Its position is
//   where its axis crosses the plateau, its axis the unit vector along it pointing out of the top.
//
// The design (the table) is the truth; the mesh is its surface sampled on a grid (signed
// distance, VTK's flying edges), within about a tenth of the voxel on smooth faces; edges are
// rounded by up to half a voxel.

#include "registration/triangle_mesh.h"

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace ostnav::preop {

enum class HoleKind { kTaper, kThrough };
const char* ToString(HoleKind kind);  // "taper", "through"

struct BlockHole {
  int id = 0;      // 1..215: taper holes first, region by region, then through holes
  int region = 0;  // 1..9
  HoleKind kind = HoleKind::kTaper;
  Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();  // block frame, see above
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();        // unit, out of the hole
  double diameter_mm = 0;                                 // at the surface
  double depth_mm = 0;  // along the axis: cone height, or the length of the through hole
};

struct AccuracyBlock {
  std::uint32_t seed = 1;
  Eigen::Vector3d size_mm{180, 150, 0};    // footprint; heights per region in plateau_heights_mm
  std::vector<double> plateau_heights_mm;  // 9, region 1 first
  std::vector<BlockHole> holes;
  double taper_half_angle_rad = 0;

  double PlateauHeight(int region) const { return plateau_heights_mm.at(region - 1); }
};

// The design, deterministic for a seed.
AccuracyBlock DesignAccuracyBlock(std::uint32_t seed = 1);

// The block's surface in the block frame, sampled with `voxel_mm` (0.5 mm: about 9 M samples).
registration::TriangleMesh AccuracyBlockMesh(const AccuracyBlock& block, double voxel_mm = 0.5);

// The ground-truth table of every hole: CSV (a header line, then one line per hole:
// id,region,kind,x_mm,y_mm,z_mm,axis_x,axis_y,axis_z,diameter_mm,depth_mm) and JSON (the same,
// with the frame and the definitions).
std::string HoleTableCsv(const AccuracyBlock& block);
std::string HoleTableJson(const AccuracyBlock& block);

}  // namespace ostnav::preop
