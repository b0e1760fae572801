// Closest point on a triangle against closed forms, and the tree against brute force.
#include "registration/closest_point.h"

#include "core/refused_input.h"
#include "tests/support/test_surfaces.h"

#include <Eigen/Geometry>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

namespace ostnav::registration {
namespace {

using R = TriangleRegion;

// The right triangle (0,0,0), (4,0,0), (0,3,0) in the plane z = 0.
const Eigen::Vector3d kA(0, 0, 0), kB(4, 0, 0), kC(0, 3, 0);

void ExpectClosest(const Eigen::Vector3d& p, const Eigen::Vector3d& expected,
                   TriangleRegion region) {
  const PointOnTriangle result = ClosestPointOnTriangle(p, kA, kB, kC);
  EXPECT_LT((result.point - expected).norm(), 1e-12) << result.point.transpose();
  EXPECT_EQ(result.region, region);
}

TEST(ClosestPointOnTriangleTest, EveryRegionMatchesItsClosedForm) {
  // Above the face: the orthogonal projection.
  ExpectClosest({1, 1, 5}, {1, 1, 0}, R::kFace);
  ExpectClosest({0.5, 2, -3}, {0.5, 2, 0}, R::kFace);
  // Beyond a corner: the corner.
  ExpectClosest({-1, -1, 2}, kA, R::kVertexA);
  ExpectClosest({6, -1, 0}, kB, R::kVertexB);
  ExpectClosest({-1, 5, 1}, kC, R::kVertexC);
  // Beside an edge: the projection onto the edge.
  ExpectClosest({2, -2, 1}, {2, 0, 0}, R::kEdgeAB);
  ExpectClosest({-2, 1, 0}, {0, 1, 0}, R::kEdgeCA);
  // Edge BC: b + t (c - b) with t = (p - b).(c - b) / |c - b|^2 = 9 / 25 for p = (4, 3, 2).
  ExpectClosest({4, 3, 2}, {4 - 4 * 0.36, 3 * 0.36, 0}, R::kEdgeBC);
  // On the triangle itself: the point.
  ExpectClosest({1, 1, 0}, {1, 1, 0}, R::kFace);
}

TEST(ClosestPointOnTriangleTest, ZeroAreaTrianglesAreTheirSegments) {
  // Collinear corners: the segment from (0,0,0) to (2,0,0).
  const PointOnTriangle on_line =
      ClosestPointOnTriangle({1, 1, 0}, {0, 0, 0}, {1, 0, 0}, {2, 0, 0});
  EXPECT_LT((on_line.point - Eigen::Vector3d(1, 0, 0)).norm(), 1e-12);
  const PointOnTriangle past_end =
      ClosestPointOnTriangle({5, 1, 0}, {0, 0, 0}, {1, 0, 0}, {2, 0, 0});
  EXPECT_LT((past_end.point - Eigen::Vector3d(2, 0, 0)).norm(), 1e-12);
  // All corners at one place: that point.
  const Eigen::Vector3d q(3, 4, 5);
  EXPECT_LT((ClosestPointOnTriangle({0, 0, 0}, q, q, q).point - q).norm(), 1e-12);
}

// A head of about 20k triangles keeps the brute force (10,000 x 20,000 triangles) to seconds.
class ClosestPointTreeTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { mesh_ = new TriangleMesh(MakeHeadSurface(20000)); }
  static void TearDownTestSuite() { delete mesh_; }
  static TriangleMesh* mesh_;
};
TriangleMesh* ClosestPointTreeTest::mesh_ = nullptr;

double BruteForceDistance(const TriangleMesh& mesh, const Eigen::Vector3d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& [a, b, c] : mesh.triangles) {
    const PointOnTriangle q = ClosestPointOnTriangle(p, mesh.vertices[static_cast<size_t>(a)],
                                                     mesh.vertices[static_cast<size_t>(b)],
                                                     mesh.vertices[static_cast<size_t>(c)]);
    best = std::min(best, (q.point - p).norm());
  }
  return best;
}

// `count` points on the surface moved off it by Gaussian noise per axis: every `far_every`-th by
// `far_sigma_mm`, the others by `near_sigma_mm`.
std::vector<Eigen::Vector3d> QueriesOffTheSurface(const TriangleMesh& mesh, int count,
                                                  int far_every, double far_sigma_mm,
                                                  double near_sigma_mm, std::mt19937& rng) {
  std::vector<Eigen::Vector3d> queries = SampleSurface(mesh, count, rng);
  std::normal_distribution<double> off(0, 1);
  for (size_t i = 0; i < queries.size(); ++i) {
    const double sigma = i % static_cast<size_t>(far_every) == 0 ? far_sigma_mm : near_sigma_mm;
    queries[i] += sigma * Eigen::Vector3d(off(rng), off(rng), off(rng));
  }
  return queries;
}

TEST_F(ClosestPointTreeTest, AgreesWithBruteForceOn10000Queries) {
  const TriangleMesh& mesh = *mesh_;
  ASSERT_GT(mesh.triangles.size(), 15000u);
  const ClosestPointTree tree(mesh);
  EXPECT_EQ(tree.triangle_count(), static_cast<int>(mesh.triangles.size()));

  // Half near the skin (where ICP asks: up to a few mm off), half anywhere in a box 30 mm larger
  // than the head on every side (inside and outside).
  std::mt19937 rng(42);
  std::vector<Eigen::Vector3d> queries = SampleSurface(mesh, 5000, rng);
  std::normal_distribution<double> off(0, 3);
  for (Eigen::Vector3d& q : queries) q += Eigen::Vector3d(off(rng), off(rng), off(rng));
  std::uniform_real_distribution<double> x(-110, 110), y(-130, 150), z(-150, 150);
  for (int i = 0; i < 5000; ++i) queries.emplace_back(x(rng), y(rng), z(rng));

  std::uniform_int_distribution<int> any_triangle(0, tree.triangle_count() - 1);
  for (size_t i = 0; i < queries.size(); ++i) {
    const Eigen::Vector3d& p = queries[i];
    const double expected = BruteForceDistance(mesh, p);
    const SurfacePoint found = tree.Closest(p);
    ASSERT_NEAR(found.distance_mm, expected, 1e-9) << "query " << i << " " << p.transpose();
    // The reported point is on the reported triangle, at the reported distance.
    const auto& [a, b, c] = mesh.triangles[static_cast<size_t>(found.triangle)];
    const Eigen::Vector3d& va = mesh.vertices[static_cast<size_t>(a)];
    const Eigen::Vector3d& vb = mesh.vertices[static_cast<size_t>(b)];
    const Eigen::Vector3d& vc = mesh.vertices[static_cast<size_t>(c)];
    ASSERT_LT((ClosestPointOnTriangle(p, va, vb, vc).point - found.point).norm(), 1e-12);
    ASSERT_NEAR((found.point - p).norm(), found.distance_mm, 1e-12);
    // The normal is the triangle's unit normal.
    ASSERT_LT((found.normal - (vb - va).cross(vc - va).normalized()).norm(), 1e-12);
    // A hint, good or random, changes the speed, not the answer.
    ASSERT_NEAR(tree.Closest(p, found.triangle).distance_mm, expected, 1e-9);
    ASSERT_NEAR(tree.Closest(p, any_triangle(rng)).distance_mm, expected, 1e-9);
  }
}

// A neighbourhood gathered at c answers exactly for queries within its reach of c (from its
// triangles alone) and beyond it (by a tree search, after which it is gathered anew): queries at
// c plus steps of up to twice the reach, as an ICP point settles or jumps, against brute force.
TEST_F(ClosestPointTreeTest, NeighbourhoodAnswersAgreeWithBruteForce) {
  const TriangleMesh& mesh = *mesh_;
  const ClosestPointTree tree(mesh);
  std::mt19937 rng(7);
  // Near the skin, and outliers up to 20 mm off (whose wide neighbourhoods overflow).
  constexpr int kCenters = 500;  // x 2 reaches x 6 queries x 20k triangles of brute force: 3 s
  std::vector<Eigen::Vector3d> centers = SampleSurface(mesh, kCenters, rng);
  std::normal_distribution<double> off(0, 0.5);
  for (size_t i = 0; i < centers.size(); ++i) {
    const double sigma = i % 10 == 0 ? 20.0 : 0.5;
    centers[i] += sigma / 0.5 * Eigen::Vector3d(off(rng), off(rng), off(rng));
  }
  std::uniform_real_distribution<double> unit(-1, 1);
  int within_reach = 0, certified = 0;
  for (const double reach : {0.25, 1.0}) {
    for (size_t i = 0; i < centers.size(); ++i) {
      ClosestPointTree::Neighbourhood neighbourhood;
      const SurfacePoint first = tree.Closest(centers[i], neighbourhood, reach);
      ASSERT_NEAR(first.distance_mm, BruteForceDistance(mesh, centers[i]), 1e-9) << i;
      EXPECT_LE(neighbourhood.reach_mm(), reach);
      certified += neighbourhood.reach_mm() > 0;
      // Five steps from the centre, from well inside the reach to twice it, in any direction.
      for (int step = 0; step < 5; ++step) {
        Eigen::Vector3d direction(unit(rng), unit(rng), unit(rng));
        direction.normalize();
        const Eigen::Vector3d query = centers[i] + (0.1 + 0.45 * step) * reach * direction;
        within_reach += neighbourhood.reach_mm() > 0 &&
                        (query - neighbourhood.center()).norm() < neighbourhood.reach_mm();
        const SurfacePoint found = tree.Closest(query, neighbourhood, reach);
        ASSERT_NEAR(found.distance_mm, BruteForceDistance(mesh, query), 1e-9)
            << "centre " << i << " step " << step << " reach " << reach;
        ASSERT_NEAR((found.point - query).norm(), found.distance_mm, 1e-12);
      }
    }
  }
  // Most surface points get a certificate, and many later queries are answered from it.
  EXPECT_GT(certified, 2 * kCenters * 8 / 10);
  EXPECT_GT(within_reach, 2 * kCenters);
  // A neighbourhood gathered by another tree is not used: the answer is this tree's.
  const TriangleMesh square = MakeFlatSquare(10, 2);
  const ClosestPointTree other(square);
  ClosestPointTree::Neighbourhood foreign;
  other.Closest(Eigen::Vector3d(0, 0, 1), foreign, 1.0);
  const Eigen::Vector3d q(0, 0, 1);
  EXPECT_NEAR(tree.Closest(q, foreign, 1.0).distance_mm, BruteForceDistance(mesh, q), 1e-9);
}

// A search bounded by a maximum distance (ICP's gate) finds the exact closest point when the
// surface is that near and nothing otherwise, leaving the neighbourhood as it was: against brute
// force, for queries near the skin and far from it, with limits on both sides of the distance.
TEST_F(ClosestPointTreeTest, BoundedSearchAgreesWithBruteForce) {
  const TriangleMesh& mesh = *mesh_;
  const ClosestPointTree tree(mesh);
  std::mt19937 rng(11);
  // A quarter like outliers, the rest like inliers.
  const std::vector<Eigen::Vector3d> queries = QueriesOffTheSurface(mesh, 1000, 4, 8.0, 0.3, rng);
  std::uniform_real_distribution<double> factor(0.5, 1.5);
  int found = 0, nothing = 0;
  for (size_t i = 0; i < queries.size(); ++i) {
    const Eigen::Vector3d& p = queries[i];
    const double expected = BruteForceDistance(mesh, p);
    const double max_distance = factor(rng) * expected;
    ClosestPointTree::Neighbourhood neighbourhood;
    const SurfacePoint gathered = tree.Closest(p, neighbourhood, 0.1);  // sets a hint
    ASSERT_NEAR(gathered.distance_mm, expected, 1e-9);
    const Eigen::Vector3d moved = p + Eigen::Vector3d(0.3, -0.2, 0.1);  // beyond the reach
    const double expected_moved = BruteForceDistance(mesh, moved);
    const SurfacePoint bounded = tree.ClosestWithin(moved, max_distance, neighbourhood, 0.1);
    if (expected_moved <= max_distance) {
      ++found;
      ASSERT_NEAR(bounded.distance_mm, expected_moved, 1e-9) << "query " << i;
      ASSERT_GE(bounded.triangle, 0);
      EXPECT_LT((neighbourhood.center() - moved).norm(), 1e-12);  // gathered anew there
    } else {
      ++nothing;
      ASSERT_EQ(bounded.triangle, -1)
          << "query " << i << ": " << bounded.distance_mm << " > " << max_distance;
      ASSERT_TRUE(std::isinf(bounded.distance_mm));
      EXPECT_LT((neighbourhood.center() - p).norm(), 1e-12);  // left as it was
    }
    // Without a neighbourhood, through the certified path and with an infinite limit as well.
    ClosestPointTree::Neighbourhood fresh;
    const double limit = factor(rng) * expected;
    const SurfacePoint plain = tree.ClosestWithin(p, limit, fresh, 0);
    if (expected <= limit) {
      ASSERT_NEAR(plain.distance_mm, expected, 1e-9);
    } else {
      ASSERT_EQ(plain.triangle, -1);
    }
    ASSERT_NEAR(
        tree.ClosestWithin(p, std::numeric_limits<double>::infinity(), fresh, 0.05).distance_mm,
        expected, 1e-9);
    ASSERT_NEAR(tree.ClosestWithin(p + Eigen::Vector3d(0.01, 0, 0), 1e9, fresh, 0).distance_mm,
                BruteForceDistance(mesh, p + Eigen::Vector3d(0.01, 0, 0)), 1e-9);
  }
  // Both outcomes occur often.
  EXPECT_GT(found, 200);
  EXPECT_GT(nothing, 200);
  ClosestPointTree::Neighbourhood neighbourhood;
  EXPECT_THROW(tree.ClosestWithin(Eigen::Vector3d::Zero(), std::nan(""), neighbourhood, 0),
               RefusedInput);
}

// An approximate search (ICP's first coarse iterations) returns a surface point at most
// (1 + relative error) times as far as the closest one, against brute force, near the skin and
// far from it; within a limit it finds one whenever the surface is that near; it does settle for
// a farther point often enough to save work; relative error 0 is the exact search.
TEST_F(ClosestPointTreeTest, ApproximateSearchIsWithinItsRelativeError) {
  const TriangleMesh& mesh = *mesh_;
  const ClosestPointTree tree(mesh);
  std::mt19937 rng(13);
  // Half like the points of a coarse start, half nearer.
  const std::vector<Eigen::Vector3d> queries = QueriesOffTheSurface(mesh, 600, 2, 8.0, 0.5, rng);
  std::uniform_real_distribution<double> factor(0.5, 2.0);
  int farther = 0, found = 0, nothing = 0;
  for (const double relative_error : {0.5, 1.0}) {
    for (size_t i = 0; i < queries.size(); ++i) {
      const Eigen::Vector3d& p = queries[i];
      const double expected = BruteForceDistance(mesh, p);
      ClosestPointTree::Neighbourhood neighbourhood;
      const SurfacePoint any = tree.ApproximatelyClosestWithin(
          p, std::numeric_limits<double>::infinity(), relative_error, neighbourhood);
      ASSERT_GE(any.distance_mm, expected - 1e-9) << "query " << i;
      ASSERT_LE(any.distance_mm, (1 + relative_error) * expected + 1e-9) << "query " << i;
      // A real point of the triangle it names, at the distance it says.
      ASSERT_NEAR((any.point - p).norm(), any.distance_mm, 1e-12);
      const auto& [a, b, c] = mesh.triangles[static_cast<size_t>(any.triangle)];
      ASSERT_LT((ClosestPointOnTriangle(p, mesh.vertices[static_cast<size_t>(a)],
                                        mesh.vertices[static_cast<size_t>(b)],
                                        mesh.vertices[static_cast<size_t>(c)])
                     .point -
                 any.point)
                    .norm(),
                1e-12);
      EXPECT_LT(neighbourhood.reach_mm(), 0);  // a hint only: nothing is certified
      farther += any.distance_mm > expected + 1e-6;
      // Within a limit on either side of the distance.
      const double limit = factor(rng) * expected;
      ClosestPointTree::Neighbourhood fresh;
      const SurfacePoint bounded = tree.ApproximatelyClosestWithin(p, limit, relative_error, fresh);
      if (expected <= limit) {
        ++found;
        ASSERT_GE(bounded.triangle, 0) << "query " << i << ": nothing within " << limit;
        ASSERT_LE(bounded.distance_mm, limit);
        ASSERT_LE(bounded.distance_mm, (1 + relative_error) * expected + 1e-9);
      } else {
        ++nothing;
        ASSERT_EQ(bounded.triangle, -1) << "query " << i;
      }
      // No relative error: exact.
      ASSERT_NEAR(tree.ApproximatelyClosestWithin(p, 1e9, 0.0, fresh).distance_mm, expected, 1e-9);
    }
  }
  EXPECT_GT(farther, 60);  // of 1,200 answers
  EXPECT_GT(found, 300);
  EXPECT_GT(nothing, 150);
  // A neighbourhood that certifies the query gives the exact answer.
  ClosestPointTree::Neighbourhood gathered;
  const Eigen::Vector3d q = queries[1];
  tree.Closest(q, gathered, 0.2);
  ASSERT_GT(gathered.reach_mm(), 0);
  EXPECT_NEAR(tree.ApproximatelyClosestWithin(q, 1e9, 1.0, gathered).distance_mm,
              BruteForceDistance(mesh, q), 1e-9);
  // Relative errors that mean nothing are refused.
  for (const double bad : {-0.1, std::nan(""), std::numeric_limits<double>::infinity()}) {
    EXPECT_THROW(tree.ApproximatelyClosestWithin(q, 1e9, bad, gathered), RefusedInput) << bad;
  }
}

// Asking for the memory of a later query changes no answer, and any point may be passed: on the
// surface, far off it, outside the cells' space, not finite; every stage.
TEST_F(ClosestPointTreeTest, PrefetchingChangesNoAnswer) {
  const TriangleMesh& mesh = *mesh_;
  const ClosestPointTree tree(mesh);
  std::mt19937 rng(17);
  std::vector<Eigen::Vector3d> queries = SampleSurface(mesh, 50, rng);
  queries.push_back(Eigen::Vector3d(1e12, -1e12, 0));
  queries.push_back(Eigen::Vector3d(0, 0, 1e300));
  queries.push_back(Eigen::Vector3d(std::nan(""), 0, 0));
  queries.push_back(Eigen::Vector3d(0, -std::numeric_limits<double>::infinity(), 0));
  for (const Eigen::Vector3d& p : queries) {
    for (int stage = 0; stage <= 4; ++stage) tree.PrefetchCell(p, stage);
  }
  for (size_t i = 0; i + 4 < queries.size(); ++i) {
    ASSERT_NEAR(tree.Closest(queries[i]).distance_mm, BruteForceDistance(mesh, queries[i]), 1e-9);
  }
}

TEST(ClosestPointTreeRefusalTest, RefusesEmptyOrInvalidMeshesAndNonFiniteQueries) {
  EXPECT_THROW(ClosestPointTree(TriangleMesh{}), RefusedInput);
  TriangleMesh bad = MakeFlatSquare(10, 2);
  bad.triangles[3][1] = 99;
  try {
    ClosestPointTree tree(bad);
    ADD_FAILURE() << "an out-of-range vertex index was accepted";
  } catch (const RefusedInput& e) {
    EXPECT_NE(std::string(e.what()).find("triangle 3"), std::string::npos) << e.what();
  }
  const ClosestPointTree tree(MakeFlatSquare(10, 2));
  EXPECT_THROW(tree.Closest(Eigen::Vector3d(0, std::nan(""), 0)), RefusedInput);
  ClosestPointTree::Neighbourhood neighbourhood;
  EXPECT_THROW(tree.Closest(Eigen::Vector3d(0, std::nan(""), 0), neighbourhood, 1.0), RefusedInput);
  // Flat square: the closest point straight below, with the +z normal (counter-clockwise winding).
  const SurfacePoint above = tree.Closest(Eigen::Vector3d(1, 2, 7));
  EXPECT_NEAR(above.distance_mm, 7, 1e-12);
  EXPECT_LT((above.normal - Eigen::Vector3d(0, 0, 1)).norm(), 1e-12);
}

}  // namespace
}  // namespace ostnav::registration
