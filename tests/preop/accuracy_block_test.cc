// The accuracy block: the table has what S1 describes (175 taper holes, 40 through holes, 9
// regions), and the mesh has a hole of the right size wherever the table says.
#include "preop/accuracy_block.h"

#include "preop/surface.h"
#include "registration/closest_point.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

namespace ostnav::preop {
namespace {

TEST(AccuracyBlockTest, TableHasTheHolesOfS1InNineRegions) {
  const AccuracyBlock block = DesignAccuracyBlock();
  std::map<HoleKind, int> kinds;
  std::map<int, int> regions;
  for (const BlockHole& h : block.holes) {
    ++kinds[h.kind];
    ++regions[h.region];
    EXPECT_NEAR(h.axis.norm(), 1.0, 1e-12);
    EXPECT_EQ(h.diameter_mm, h.kind == HoleKind::kTaper ? 5.0 : 4.2);
  }
  EXPECT_EQ(kinds[HoleKind::kTaper], 175);
  EXPECT_EQ(kinds[HoleKind::kThrough], 40);
  EXPECT_EQ(regions.size(), 9u);
  // Holes do not overlap: openings at least 2 mm of material apart.
  for (std::size_t a = 0; a < block.holes.size(); ++a) {
    for (std::size_t b = a + 1; b < block.holes.size(); ++b) {
      const BlockHole& p = block.holes[a];
      const BlockHole& q = block.holes[b];
      const Eigen::Vector3d top_p =
          p.kind == HoleKind::kTaper ? p.position_mm + p.axis * p.depth_mm : p.position_mm;
      const Eigen::Vector3d top_q =
          q.kind == HoleKind::kTaper ? q.position_mm + q.axis * q.depth_mm : q.position_mm;
      EXPECT_GT((top_p - top_q).head<2>().norm(), (p.diameter_mm + q.diameter_mm) / 2 + 2)
          << p.id << " and " << q.id;
    }
  }
  // Deterministic, and the two tables say the same.
  EXPECT_EQ(HoleTableCsv(DesignAccuracyBlock()), HoleTableCsv(block));
  EXPECT_NE(HoleTableCsv(DesignAccuracyBlock(2)), HoleTableCsv(block));
  const nlohmann::json json = nlohmann::json::parse(HoleTableJson(block));
  ASSERT_EQ(json["holes"].size(), 215u);
  EXPECT_EQ(json["holes"][214]["kind"], "through");
  std::istringstream csv(HoleTableCsv(block));
  std::string line;
  int lines = 0;
  while (std::getline(csv, line)) ++lines;
  EXPECT_EQ(lines, 216);
}

// models/accuracy_block_holes.csv is what the generator makes (numbers within 1e-9 mm).
TEST(AccuracyBlockTest, CommittedTableMatchesTheGenerator) {
  std::ifstream file(std::string(OSTNAV_SOURCE_DIR) + "/models/accuracy_block_holes.csv");
  ASSERT_TRUE(file) << "models/accuracy_block_holes.csv";
  std::istringstream generated(HoleTableCsv(DesignAccuracyBlock(1)));
  std::string committed_line, generated_line;
  int lines = 0;
  while (std::getline(generated, generated_line)) {
    ASSERT_TRUE(std::getline(file, committed_line)) << "the committed table is shorter";
    ++lines;
    if (lines == 1) {
      EXPECT_EQ(committed_line, generated_line);
      continue;
    }
    std::istringstream a(committed_line), b(generated_line);
    std::string x, y;
    int field = 0;
    while (std::getline(b, y, ',')) {
      ASSERT_TRUE(std::getline(a, x, ',')) << "line " << lines;
      if (field++ == 2) {
        EXPECT_EQ(x, y);
      } else {
        EXPECT_NEAR(std::stod(x), std::stod(y), 1e-9) << "line " << lines << " field " << field;
      }
    }
  }
  EXPECT_FALSE(std::getline(file, committed_line)) << "the committed table is longer";
}

TEST(AccuracyBlockTest, MeshHasEachHoleWhereTheTableSays) {
  const AccuracyBlock block = DesignAccuracyBlock();
  const registration::TriangleMesh mesh = AccuracyBlockMesh(block, 0.5);
  const SurfaceMeasures measures = MeasureSurface(mesh);
  std::cout << measures.triangles << " triangles, " << measures.volume_mm3 << " mm^3\n";
  EXPECT_TRUE(measures.closed());
  // Each through hole is a handle: Euler characteristic 2 - 2 * 40.
  const long euler = static_cast<long>(measures.vertices) -
                     static_cast<long>(3 * measures.triangles / 2) +
                     static_cast<long>(measures.triangles);
  EXPECT_EQ(euler, 2 - 2 * 40);

  const registration::ClosestPointTree tree(mesh);
  double worst_taper = 0, worst_through = 0;
  for (const BlockHole& h : block.holes) {
    if (h.kind == HoleKind::kTaper) {
      // On the axis at height t above the apex the cone's wall is t sin(half angle) away.
      for (double t : {1.0, 1.5, 2.0, 2.5}) {
        const double found = tree.Closest(h.position_mm + t * h.axis).distance_mm;
        worst_taper =
            std::max(worst_taper, std::abs(found - t * std::sin(block.taper_half_angle_rad)));
      }
    } else {
      for (double fraction : {0.25, 0.5, 0.75}) {
        const double found =
            tree.Closest(h.position_mm - fraction * h.depth_mm * h.axis).distance_mm;
        worst_through = std::max(worst_through, std::abs(found - h.diameter_mm / 2));
      }
    }
  }
  std::cout << "worst deviation from the table: taper walls " << worst_taper
            << " mm, through-hole walls " << worst_through << " mm\n";
  EXPECT_LT(worst_taper, 0.15);  // the apex, a point, is rounded by the 0.5 mm grid
  EXPECT_LT(worst_through, 0.1);
  // Between holes there is material: the top surface is right there, not a hole's wall.
  const BlockHole& first = block.holes.front();
  const Eigen::Vector3d between = first.position_mm + Eigen::Vector3d(5.5, 4.5, first.depth_mm);
  EXPECT_LT(tree.Closest(between).distance_mm, 0.05);
}

}  // namespace
}  // namespace ostnav::preop
