#include "registration/closest_point.h"

#include "core/refused_input.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

namespace ostnav::registration {
namespace {

constexpr int kLeafSize = 8;
// Deep enough for any tree built by median splits over 2^31 triangles (depth <= 32), twice.
constexpr int kStackSize = 64;
// Added to the gathering radius: far above the rounding error of the distances (1e-13 mm).
constexpr double kRoundingMarginMm = 1e-6;

// Surface cells. The cube side in mean edge lengths and the margin in cube sides: on the
// 200k-triangle head (edges about 1.1 mm) cubes of 2.2 mm with 0.37 mm margins, about 6 cubes per
// triangle, certify the queries of ICP's inliers (0.25 mm noise) from one list
// (bench/icp_bench.cc). Cubes grow where a mesh would list more than kMaxCellsPerTriangle per
// triangle (e.g. a few huge triangles).
constexpr double kCellEdges = 2.0;
constexpr double kCellMarginFraction = 1.0 / 6;
constexpr double kMaxCellsPerTriangle = 12;
constexpr int kCellBits = 21;  // cube coordinates per axis in [0, 2^21), packed into one key
constexpr double kCellLimit = static_cast<double>(1 << kCellBits);

std::uint64_t CellKey(double i, double j, double k) {
  return (static_cast<std::uint64_t>(i) << (2 * kCellBits)) |
         (static_cast<std::uint64_t>(j) << kCellBits) | static_cast<std::uint64_t>(k);
}

PointOnTriangle ClosestPointOnSegment(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                      const Eigen::Vector3d& b, TriangleRegion edge,
                                      TriangleRegion at_a, TriangleRegion at_b) {
  const Eigen::Vector3d ab = b - a;
  const double length2 = ab.squaredNorm();
  const double t = length2 > 0 ? (p - a).dot(ab) / length2 : 0.0;
  if (t <= 0) return {a, at_a};
  if (t >= 1) return {b, at_b};
  return {a + t * ab, edge};
}

// A triangle whose corners are collinear or coincide: the closest of its three edges.
PointOnTriangle ClosestPointOnDegenerateTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                                 const Eigen::Vector3d& b,
                                                 const Eigen::Vector3d& c) {
  using R = TriangleRegion;
  const PointOnTriangle candidates[3] = {
      ClosestPointOnSegment(p, a, b, R::kEdgeAB, R::kVertexA, R::kVertexB),
      ClosestPointOnSegment(p, b, c, R::kEdgeBC, R::kVertexB, R::kVertexC),
      ClosestPointOnSegment(p, c, a, R::kEdgeCA, R::kVertexC, R::kVertexA)};
  const PointOnTriangle* best = &candidates[0];
  for (const PointOnTriangle& candidate : candidates) {
    if ((candidate.point - p).squaredNorm() < (best->point - p).squaredNorm()) best = &candidate;
  }
  return *best;
}

// Ericson's method: find the Voronoi region of the triangle that contains p from the signs of a
// few dot products, then project onto that vertex, edge or the face. Needs a non-zero area.
PointOnTriangle ClosestPointOnProperTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                             const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  using R = TriangleRegion;
  const Eigen::Vector3d ab = b - a;
  const Eigen::Vector3d ac = c - a;
  const Eigen::Vector3d ap = p - a;
  const double d1 = ab.dot(ap);
  const double d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return {a, R::kVertexA};

  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp);
  const double d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return {b, R::kVertexB};

  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return {a + (d1 / (d1 - d3)) * ab, R::kEdgeAB};

  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp);
  const double d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return {c, R::kVertexC};

  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return {a + (d2 / (d2 - d6)) * ac, R::kEdgeCA};

  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    return {b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b), R::kEdgeBC};
  }
  const double denominator = 1.0 / (va + vb + vc);
  return {a + (vb * denominator) * ab + (vc * denominator) * ac, R::kFace};
}

// sin^2 of the smallest corner angle below this (about 1e-10 rad) is treated as zero area.
bool IsDegenerate(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a;
  const Eigen::Vector3d ac = c - a;
  return ab.cross(ac).squaredNorm() <= 1e-20 * ab.squaredNorm() * ac.squaredNorm();
}

// Cell lists are scanned in chunks of this many (their balls' distances kept on the stack).
constexpr int kScanChunk = 64;

double SquaredDistanceToBox(const Eigen::Vector3d& p, const float lower[3], const float upper[3]) {
  double d2 = 0;
  for (int k = 0; k < 3; ++k) {
    const double below = lower[k] - p[k];
    const double above = p[k] - upper[k];
    const double outside = std::max({below, above, 0.0});
    d2 += outside * outside;
  }
  return d2;
}

}  // namespace

PointOnTriangle ClosestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                       const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  if (IsDegenerate(a, b, c)) return ClosestPointOnDegenerateTriangle(p, a, b, c);
  return ClosestPointOnProperTriangle(p, a, b, c);
}

ClosestPointTree::ClosestPointTree(const TriangleMesh& mesh) {
  if (mesh.triangles.empty()) {
    throw RefusedInput("closest-point tree: the mesh has no triangles");
  }
  if (const std::string problem = MeshProblem(mesh); !problem.empty()) {
    throw RefusedInput("closest-point tree: invalid mesh: " + problem);
  }
  const int n = static_cast<int>(mesh.triangles.size());
  std::vector<Triangle> unordered(static_cast<size_t>(n));
  std::vector<Eigen::Vector3d> centroids(static_cast<size_t>(n));
  for (int t = 0; t < n; ++t) {
    const auto& [ia, ib, ic] = mesh.triangles[static_cast<size_t>(t)];
    Triangle& triangle = unordered[static_cast<size_t>(t)];
    triangle.a = mesh.vertices[static_cast<size_t>(ia)];
    triangle.b = mesh.vertices[static_cast<size_t>(ib)];
    triangle.c = mesh.vertices[static_cast<size_t>(ic)];
    triangle.mesh_index = t;
    triangle.degenerate = IsDegenerate(triangle.a, triangle.b, triangle.c);
    centroids[static_cast<size_t>(t)] = (triangle.a + triangle.b + triangle.c) / 3.0;
    triangle.normal =
        triangle.degenerate
            ? Eigen::Vector3d::Zero()
            : Eigen::Vector3d(
                  (triangle.b - triangle.a).cross(triangle.c - triangle.a).normalized());
  }
  std::vector<int> order(static_cast<size_t>(n));
  for (int t = 0; t < n; ++t) order[static_cast<size_t>(t)] = t;
  nodes_.reserve(static_cast<size_t>(2 * n / kLeafSize + 1));  // about n / 2 nodes
  leaves_.reserve(static_cast<size_t>(2 * n / kLeafSize + 1));
  root_ = Build(order, centroids, 0, n, unordered);

  triangles_.resize(static_cast<size_t>(n));
  tree_position_.resize(static_cast<size_t>(n));
  spheres_.resize(static_cast<size_t>(n));
  std::vector<Eigen::Vector3d> lower(static_cast<size_t>(n)), upper(static_cast<size_t>(n));
  double edge_sum = 0;
  for (int i = 0; i < n; ++i) {
    const Triangle& t = triangles_[static_cast<size_t>(i)] =
        unordered[static_cast<size_t>(order[static_cast<size_t>(i)])];
    tree_position_[static_cast<size_t>(order[static_cast<size_t>(i)])] = i;
    lower[static_cast<size_t>(i)] = t.a.cwiseMin(t.b).cwiseMin(t.c);
    upper[static_cast<size_t>(i)] = t.a.cwiseMax(t.b).cwiseMax(t.c);
    edge_sum += (t.b - t.a).norm() + (t.c - t.b).norm() + (t.a - t.c).norm();
    // The ball about the float centre that holds the corners, rounded outwards.
    const Eigen::Vector3f center = ((t.a + t.b + t.c) / 3.0).cast<float>();
    const Eigen::Vector3d c = center.cast<double>();
    const double radius =
        std::max({(t.a - c).norm(), (t.b - c).norm(), (t.c - c).norm()}) * (1 + 1e-12) + 1e-9;
    Sphere& sphere = spheres_[static_cast<size_t>(i)];
    for (int k = 0; k < 3; ++k) sphere.center[k] = center[k];
    sphere.radius = static_cast<float>(radius);
    if (sphere.radius < radius) {
      sphere.radius = std::nextafter(sphere.radius, std::numeric_limits<float>::infinity());
    }
  }
  BuildCells(lower, upper, edge_sum / (3.0 * n));
}

size_t ClosestPointTree::CellHomeSlot(std::uint64_t key) const {
  return static_cast<size_t>((key * 0x9E3779B97F4A7C15ull) >> 20) & (cell_slots_.size() - 1);
}

size_t ClosestPointTree::CellSlotOf(std::uint64_t key) const {
  const size_t mask = cell_slots_.size() - 1;
  size_t slot = CellHomeSlot(key);
  while (cell_slots_[slot].count != 0 && cell_slots_[slot].key != key) slot = (slot + 1) & mask;
  return slot;
}

void ClosestPointTree::BuildCells(const std::vector<Eigen::Vector3d>& lower,
                                  const std::vector<Eigen::Vector3d>& upper, double mean_edge_mm) {
  const size_t n = lower.size();
  Eigen::Vector3d mesh_lower = lower[0], mesh_upper = upper[0];
  for (size_t t = 0; t < n; ++t) {
    mesh_lower = mesh_lower.cwiseMin(lower[t]);
    mesh_upper = mesh_upper.cwiseMax(upper[t]);
  }
  const double extent = (mesh_upper - mesh_lower).maxCoeff();
  // Never more cubes along an axis than the key holds (with room for the margins), never zero.
  cell_mm_ = std::max({kCellEdges * mean_edge_mm, 4 * extent / kCellLimit, 1e-6});
  // The cubes each triangle is listed in along axis k: those its box grown by the margin meets
  // (a little more, so that rounding cannot leave one out).
  auto range = [&](size_t t, int k, double& first, double& last) {
    const double slack = cell_margin_mm_ + kRoundingMarginMm;
    first = std::floor((lower[t][k] - slack - cell_origin_[k]) / cell_mm_);
    last = std::floor((upper[t][k] + slack - cell_origin_[k]) / cell_mm_);
  };
  for (;;) {
    cell_margin_mm_ = kCellMarginFraction * cell_mm_;
    cell_origin_ = mesh_lower - Eigen::Vector3d::Constant(cell_mm_ + cell_margin_mm_);
    double listed = 0;
    for (size_t t = 0; t < n; ++t) {
      double cubes = 1;
      for (int k = 0; k < 3; ++k) {
        double first = 0, last = 0;
        range(t, k, first, last);
        cubes *= last - first + 1;
      }
      listed += cubes;
    }
    if (listed <= kMaxCellsPerTriangle * static_cast<double>(n) + 64) break;
    cell_mm_ *= 1.5;
  }
  cell_per_mm_ = 1 / cell_mm_;
  auto for_each_cube = [&](size_t t, auto&& visit) {
    double first[3], last[3];
    for (int k = 0; k < 3; ++k) range(t, k, first[k], last[k]);
    for (double i = first[0]; i <= last[0]; ++i) {
      for (double j = first[1]; j <= last[1]; ++j) {
        for (double k = first[2]; k <= last[2]; ++k) visit(CellKey(i, j, k));
      }
    }
  };
  // Count the triangles of each cube (growing the table to stay at most half full), then lay the
  // lists out one after the other, each in tree order.
  cell_slots_.assign(1024, CellSlot{});
  size_t used = 0, listed = 0;
  for (size_t t = 0; t < n; ++t) {
    for_each_cube(t, [&](std::uint64_t key) {
      CellSlot& slot = cell_slots_[CellSlotOf(key)];
      if (slot.count == 0) {
        slot.key = key;
        ++used;
      }
      ++slot.count;
      ++listed;
      if (2 * used > cell_slots_.size()) {
        std::vector<CellSlot> old(2 * cell_slots_.size(), CellSlot{});
        old.swap(cell_slots_);
        for (const CellSlot& s : old) {
          if (s.count != 0) cell_slots_[CellSlotOf(s.key)] = s;
        }
      }
    });
  }
  int begin = 0;
  for (CellSlot& slot : cell_slots_) {
    slot.begin = begin;
    begin += slot.count;
  }
  cell_triangles_.resize(listed);
  std::vector<int> filled(cell_slots_.size(), 0);
  for (size_t t = 0; t < n; ++t) {
    for_each_cube(t, [&](std::uint64_t key) {
      const size_t slot = CellSlotOf(key);
      cell_triangles_[static_cast<size_t>(cell_slots_[slot].begin + filled[slot]++)] =
          static_cast<int>(t);
    });
  }
}

bool ClosestPointTree::CellKeyOf(const Eigen::Vector3d& p, std::uint64_t& key,
                                 Eigen::Vector3d& cell_lower) const {
  double index[3];
  for (int k = 0; k < 3; ++k) {
    // A product, not a quotient (a division takes tens of cycles): a query that rounding puts in
    // the neighbouring cube is still only answered from a list if its ball fits that cube.
    index[k] = std::floor((p[k] - cell_origin_[k]) * cell_per_mm_);
    if (!(index[k] >= 0 && index[k] < kCellLimit)) return false;
    cell_lower[k] = cell_origin_[k] + index[k] * cell_mm_;
  }
  key = CellKey(index[0], index[1], index[2]);
  return true;
}

const ClosestPointTree::CellSlot* ClosestPointTree::FindCell(const Eigen::Vector3d& p,
                                                             Eigen::Vector3d& cell_lower) const {
  std::uint64_t key = 0;
  if (!CellKeyOf(p, key, cell_lower)) return nullptr;
  const CellSlot& slot = cell_slots_[CellSlotOf(key)];
  return slot.count != 0 ? &slot : nullptr;
}

ClosestPointTree::Leaf ClosestPointTree::MakeLeaf(const std::vector<int>& order, int begin, int end,
                                                  const std::vector<Triangle>& unordered) {
  Leaf leaf;
  leaf.first = begin;
  leaf.count = end - begin;
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  // area-weighted
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  for (int i = begin; i < end; ++i) {
    const Triangle& t = unordered[static_cast<size_t>(order[static_cast<size_t>(i)])];
    normal += (t.b - t.a).cross(t.c - t.a);
    center += t.a + t.b + t.c;
  }
  const Eigen::Vector3f center_f = (center / (3.0 * (end - begin))).cast<float>();
  for (int k = 0; k < 3; ++k) leaf.center[k] = center_f[k];
  constexpr float kInfinity = std::numeric_limits<float>::infinity();
  if (!(normal.norm() > 0)) {
    for (double& n : leaf.normal) n = 0;
    leaf.lower = -kInfinity;
    leaf.upper = kInfinity;
    leaf.radius = kInfinity;
    return leaf;
  }
  normal.normalize();
  const Eigen::Vector3d c = center_f.cast<double>();
  double lower = std::numeric_limits<double>::infinity(), upper = -lower, radius2 = 0;
  for (int i = begin; i < end; ++i) {
    const Triangle& t = unordered[static_cast<size_t>(order[static_cast<size_t>(i)])];
    for (const Eigen::Vector3d* corner : {&t.a, &t.b, &t.c}) {
      const Eigen::Vector3d v = *corner - c;
      const double along = normal.dot(v);
      lower = std::min(lower, along);
      upper = std::max(upper, along);
      radius2 = std::max(radius2, v.squaredNorm() - along * along);
    }
  }
  for (int k = 0; k < 3; ++k) leaf.normal[k] = normal[k];
  // Outwards by far more than the rounding of these sums (1e-13 mm).
  leaf.lower = std::nextafter(static_cast<float>(lower - kRoundingMarginMm), -kInfinity);
  leaf.upper = std::nextafter(static_cast<float>(upper + kRoundingMarginMm), kInfinity);
  leaf.radius =
      std::nextafter(static_cast<float>(std::sqrt(radius2) + kRoundingMarginMm), kInfinity);
  return leaf;
}

double ClosestPointTree::LeafBound2(const Eigen::Vector3d& query, const Leaf& leaf) {
  const double vx = query.x() - leaf.center[0];
  const double vy = query.y() - leaf.center[1];
  const double vz = query.z() - leaf.center[2];
  const double along = leaf.normal[0] * vx + leaf.normal[1] * vy + leaf.normal[2] * vz;
  const double off_slab = std::max({leaf.lower - along, along - leaf.upper, 0.0});
  const double across = std::sqrt(std::max(vx * vx + vy * vy + vz * vz - along * along, 0.0));
  const double off_disc = std::max(across - leaf.radius, 0.0);
  // Less a margin for the rounding of these few operations.
  const double bound = std::sqrt(off_slab * off_slab + off_disc * off_disc) - kRoundingMarginMm;
  return bound > 0 ? bound * bound : 0.0;
}

// Builds the subtree over order[begin, end), reordering `order` so that every leaf's triangles
// are contiguous.
ClosestPointTree::Child ClosestPointTree::Build(std::vector<int>& order,
                                                std::vector<Eigen::Vector3d>& centroids, int begin,
                                                int end, const std::vector<Triangle>& unordered) {
  Eigen::Vector3d lower = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d upper = -lower;
  Eigen::Vector3d centroid_lower = lower;
  Eigen::Vector3d centroid_upper = upper;
  for (int i = begin; i < end; ++i) {
    const int t = order[static_cast<size_t>(i)];
    const Triangle& triangle = unordered[static_cast<size_t>(t)];
    for (const Eigen::Vector3d* corner : {&triangle.a, &triangle.b, &triangle.c}) {
      lower = lower.cwiseMin(*corner);
      upper = upper.cwiseMax(*corner);
    }
    centroid_lower = centroid_lower.cwiseMin(centroids[static_cast<size_t>(t)]);
    centroid_upper = centroid_upper.cwiseMax(centroids[static_cast<size_t>(t)]);
  }
  Child child;
  for (int k = 0; k < 3; ++k) {
    child.lower[k] = static_cast<float>(lower[k]);
    if (child.lower[k] > lower[k]) {
      child.lower[k] = std::nextafter(child.lower[k], -std::numeric_limits<float>::infinity());
    }
    child.upper[k] = static_cast<float>(upper[k]);
    if (child.upper[k] < upper[k]) {
      child.upper[k] = std::nextafter(child.upper[k], std::numeric_limits<float>::infinity());
    }
  }

  int axis = 0;
  const double extent = (centroid_upper - centroid_lower).maxCoeff(&axis);
  if (end - begin <= kLeafSize || extent <= 0) {
    child.index = static_cast<int>(leaves_.size());
    child.count = end - begin;
    leaves_.push_back(MakeLeaf(order, begin, end, unordered));
    return child;
  }
  const int middle = begin + (end - begin) / 2;
  std::nth_element(
      order.begin() + begin, order.begin() + middle, order.begin() + end, [&](int x, int y) {
        return centroids[static_cast<size_t>(x)][axis] < centroids[static_cast<size_t>(y)][axis];
      });
  const int index = static_cast<int>(nodes_.size());
  nodes_.push_back({});
  const Child left = Build(order, centroids, begin, middle, unordered);
  const Child right = Build(order, centroids, middle, end, unordered);
  nodes_[static_cast<size_t>(index)].children[0] = left;
  nodes_[static_cast<size_t>(index)].children[1] = right;
  child.index = index;
  child.count = 0;
  return child;
}

SurfacePoint ClosestPointTree::Closest(const Eigen::Vector3d& query) const {
  return Closest(query, -1);
}

SurfacePoint ClosestPointTree::Closest(const Eigen::Vector3d& query, int hint_triangle) const {
  if (!query.allFinite()) throw RefusedInput("closest point: the query point is not finite");
  int best = hint_triangle >= 0 && hint_triangle < triangle_count()
                 ? tree_position_[static_cast<size_t>(hint_triangle)]
                 : -1;
  double best_d2 = 0;
  Eigen::Vector3d best_point;
  Search(query, std::numeric_limits<double>::infinity(), 1.0, best, best_d2, best_point, nullptr);
  return Answer(best, best_d2, best_point);
}

SurfacePoint ClosestPointTree::Closest(const Eigen::Vector3d& query, Neighbourhood& neighbourhood,
                                       double gather_reach_mm) const {
  return ClosestWithin(query, std::numeric_limits<double>::infinity(), neighbourhood,
                       gather_reach_mm);
}

SurfacePoint ClosestPointTree::ClosestWithin(const Eigen::Vector3d& query, double max_distance_mm,
                                             Neighbourhood& neighbourhood,
                                             double gather_reach_mm) const {
  return Find(query, max_distance_mm, 1.0, neighbourhood, gather_reach_mm);
}

SurfacePoint ClosestPointTree::ApproximatelyClosestWithin(const Eigen::Vector3d& query,
                                                          double max_distance_mm,
                                                          double relative_error,
                                                          Neighbourhood& neighbourhood) const {
  if (!(relative_error >= 0) || !std::isfinite(relative_error)) {
    throw RefusedInput("closest point: the relative error must be finite and >= 0");
  }
  return Find(query, max_distance_mm, 1.0 / (1.0 + relative_error), neighbourhood, 0.0);
}

SurfacePoint ClosestPointTree::Find(const Eigen::Vector3d& query, double max_distance_mm,
                                    double shrink, Neighbourhood& neighbourhood,
                                    double gather_reach_mm) const {
  if (!query.allFinite()) throw RefusedInput("closest point: the query point is not finite");
  if (std::isnan(max_distance_mm)) {
    throw RefusedInput("closest point: the maximum distance is not a number");
  }
  const double max_d2 = max_distance_mm > 0 ? max_distance_mm * max_distance_mm : 0.0;
  if (neighbourhood.tree_ != this) neighbourhood = Neighbourhood{};
  int best = -1;
  double best_d2 = std::numeric_limits<double>::infinity();
  Eigen::Vector3d best_point = Eigen::Vector3d::Zero();
  const double reach = neighbourhood.reach_mm_;
  if (reach > 0 && (query - neighbourhood.center_).squaredNorm() < reach * reach) {
    // Certified: the nearest triangle is one of these. The same exact test as in the tree.
    for (int k = 0; k < neighbourhood.count_; ++k) {
      const int i = neighbourhood.triangles_[static_cast<size_t>(k)];
      const Triangle& t = triangles_[static_cast<size_t>(i)];
      const double plane = t.normal.dot(query - t.a);
      if (plane * plane >= best_d2) continue;
      Eigen::Vector3d point;
      const double d2 = SquaredDistance(query, i, point);
      if (d2 < best_d2) {
        best_d2 = d2;
        best = i;
        best_point = point;
      }
    }
    return best_d2 <= max_d2 ? Answer(best, best_d2, best_point) : Nothing();
  }
  best = neighbourhood.count_ > 0 ? neighbourhood.triangles_[0] : -1;
  if (gather_reach_mm > 0) {
    // One search that also keeps every triangle within the gathering margin of the nearest
    // (boxes and planes are lower bounds of the distance, so pruning by them loses none), a
    // little wider than needed so that rounding in the distances cannot matter.
    Gathering gathering;
    gathering.margin = 2 * gather_reach_mm + kRoundingMarginMm;
    Search(query, max_d2, 1.0, best, best_d2, best_point, &gathering);
    if (best < 0 || best_d2 > max_d2) return Nothing();
    neighbourhood.tree_ = this;
    neighbourhood.center_ = query;
    Gather(gathering, best, best_d2, gather_reach_mm, neighbourhood);
  } else {
    Search(query, max_d2, shrink, best, best_d2, best_point, nullptr);
    if (best < 0 || best_d2 > max_d2) return Nothing();
    neighbourhood.tree_ = this;
    neighbourhood.center_ = query;
    neighbourhood.reach_mm_ = -1;
    neighbourhood.count_ = 1;
    neighbourhood.triangles_[0] = best;
  }
  return Answer(best, best_d2, best_point);
}

SurfacePoint ClosestPointTree::Nothing() {
  SurfacePoint nothing;
  nothing.distance_mm = std::numeric_limits<double>::infinity();
  return nothing;
}

void ClosestPointTree::Prefetch(const Neighbourhood& neighbourhood) const {
  if (neighbourhood.tree_ != this || neighbourhood.reach_mm_ <= 0) return;
  for (int k = 0; k < neighbourhood.count_; ++k) {
    const char* t = reinterpret_cast<const char*>(
        &triangles_[static_cast<size_t>(neighbourhood.triangles_[static_cast<size_t>(k)])]);
    __builtin_prefetch(t);
    __builtin_prefetch(t + sizeof(Triangle) - 1);
  }
}

void ClosestPointTree::PrefetchCell(const Eigen::Vector3d& query, int stage) const {
  std::uint64_t key = 0;
  Eigen::Vector3d cell_lower;
  if (!CellKeyOf(query, key, cell_lower)) return;
  if (stage <= 1) {
    __builtin_prefetch(&cell_slots_[CellHomeSlot(key)]);
    return;
  }
  const CellSlot& slot = cell_slots_[CellSlotOf(key)];
  if (slot.count == 0) return;
  const int* list = cell_triangles_.data() + slot.begin;
  if (stage == 2) {
    for (int k = 0; k < slot.count; k += 16) __builtin_prefetch(list + k);  // 16 per line
    __builtin_prefetch(list + slot.count - 1);
    return;
  }
  for (int k = 0; k < slot.count; ++k) {
    __builtin_prefetch(&spheres_[static_cast<size_t>(list[k])]);
    // The normal and the first corner: the plane test, which most triangles of a list end at.
    const char* triangle = reinterpret_cast<const char*>(&triangles_[static_cast<size_t>(list[k])]);
    __builtin_prefetch(triangle);
    __builtin_prefetch(triangle + 2 * sizeof(Eigen::Vector3d) - 1);
  }
}

double ClosestPointTree::SquaredDistance(const Eigen::Vector3d& query, int i,
                                         Eigen::Vector3d& point) const {
  const Triangle& t = triangles_[static_cast<size_t>(i)];
  point = t.degenerate ? ClosestPointOnDegenerateTriangle(query, t.a, t.b, t.c).point
                       : ClosestPointOnProperTriangle(query, t.a, t.b, t.c).point;
  return (point - query).squaredNorm();
}

SurfacePoint ClosestPointTree::Answer(int best, double best_d2,
                                      const Eigen::Vector3d& best_point) const {
  SurfacePoint result;
  const Triangle& triangle = triangles_[static_cast<size_t>(best)];
  result.point = best_point;
  result.triangle = triangle.mesh_index;
  result.normal = triangle.normal;  // just read by the search, unlike a table by mesh index
  result.distance_mm = std::sqrt(best_d2);
  return result;
}

void ClosestPointTree::Search(const Eigen::Vector3d& query, double max_d2, double shrink, int& best,
                              double& best_d2, Eigen::Vector3d& best_point,
                              Gathering* gathering) const {
  // Until a triangle is found, the ceiling is the largest distance asked for, a little wider so
  // that rounding cannot lose a triangle at exactly that distance (the caller checks max_d2).
  const double ceiling = std::sqrt(max_d2) + kRoundingMarginMm;
  best_d2 = ceiling * ceiling;
  best_point = Eigen::Vector3d::Zero();
  // Boxes and triangles no nearer than `bound2` cannot matter: farther than the best so far or,
  // when gathering, farther than the best so far plus the gathering margin.
  double bound = gathering != nullptr ? ceiling + gathering->margin : ceiling;
  double bound2 = bound * bound;
  // Approximate (shrink < 1): only once the triangle found is within the limit asked for, so
  // that one within the limit is always found if there is one.
  const bool exact = gathering != nullptr || shrink == 1.0;
  auto tighten = [&] {
    if (exact) {
      bound = std::sqrt(best_d2) + (gathering != nullptr ? gathering->margin : 0.0);
      bound2 = gathering != nullptr ? bound * bound : best_d2;
    } else {
      bound = std::sqrt(best_d2) * (best_d2 <= max_d2 ? shrink : 1.0);
      bound2 = bound * bound;
    }
  };
  // Triangle i, the centre of whose ball (of `radius`) is sqrt(center2) from the query.
  auto test_beyond_ball = [&](int i, double center2, double radius) {
    // The ball first: it is read from a compact array, the triangle only if needed.
    const double reach = radius + bound;
    if (center2 >= reach * reach) return;
    const Triangle& t = triangles_[static_cast<size_t>(i)];
    // The distance to the triangle's plane is a lower bound: most triangles of a leaf end here.
    const double plane = t.normal.dot(query - t.a);
    if (plane * plane >= bound2) return;
    Eigen::Vector3d point;
    const double d2 = SquaredDistance(query, i, point);
    if (gathering != nullptr && d2 < bound2) gathering->Add(d2, i, bound2);
    if (d2 < best_d2) {
      best_d2 = d2;
      best = i;
      best_point = point;
      tighten();
    }
  };
  auto test_triangle = [&](int i) {
    const Sphere& sphere = spheres_[static_cast<size_t>(i)];
    test_beyond_ball(i, SquaredDistanceToCenter(query, sphere), sphere.radius);
  };
  const int hint = best;
  best = -1;
  if (hint >= 0) test_triangle(hint);

  // The query's surface cube: if the search ball stays inside the cube grown by the margin, every
  // triangle that could matter was on its list.
  Eigen::Vector3d cell_lower;
  if (const CellSlot* cell = FindCell(query, cell_lower)) {
    // The balls of the list first, then the triangle with the nearest ball centre: usually the
    // nearest triangle, whose distance then rejects most of the others by their balls alone
    // (half the exact tests; 5 % less time per ICP registration, bench/icp_bench.cc).
    const int* list = cell_triangles_.data() + cell->begin;
    for (int first = 0; first < cell->count; first += kScanChunk) {
      const int n = std::min(kScanChunk, cell->count - first);
      double center2[kScanChunk];
      float radius[kScanChunk];
      int nearest = 0;
      double nearest2 = std::numeric_limits<double>::infinity();  // in a register, not re-read
      for (int k = 0; k < n; ++k) {
        const Sphere& sphere = spheres_[static_cast<size_t>(list[first + k])];
        const double c2 = SquaredDistanceToCenter(query, sphere);
        center2[k] = c2;
        radius[k] = sphere.radius;
        if (c2 < nearest2) {
          nearest2 = c2;
          nearest = k;
        }
      }
      if (list[first + nearest] != hint) {
        test_beyond_ball(list[first + nearest], center2[nearest], radius[nearest]);
      }
      for (int k = 0; k < n; ++k) {
        if (k != nearest && list[first + k] != hint) {
          test_beyond_ball(list[first + k], center2[k], radius[k]);
        }
      }
    }
    const double radius = bound + kRoundingMarginMm;
    bool inside = true;
    for (int k = 0; k < 3; ++k) {
      inside = inside && query[k] - radius >= cell_lower[k] - cell_margin_mm_ &&
               query[k] + radius <= cell_lower[k] + cell_mm_ + cell_margin_mm_;
    }
    if (inside) {
      if (best < 0) best_d2 = std::numeric_limits<double>::infinity();
      return;
    }
    // Not certified: the tree search, with the bound found so far; it finds the gathered
    // triangles again.
    if (gathering != nullptr) {
      gathering->count = 0;
      gathering->overflow = false;
    }
  }

  // Depth-first, nearer child first; a subtree whose box is no nearer than the bound cannot hold
  // a nearer point. Leaves are tested as soon as they are reached.
  auto test_leaf = [&](const Child& child) {
    const Leaf& leaf = leaves_[static_cast<size_t>(child.index)];
    // Far from the surface (the first coarse pass, outliers at the final pose) the cylinder prunes
    // leaves whose box and balls do not: 5 % fewer instructions per ICP registration; near it the
    // test costs about what it saves, so it is not kept for far queries only (bench/icp_bench.cc).
    if (LeafBound2(query, leaf) >= bound2) return;
    for (int i = leaf.first; i < leaf.first + leaf.count; ++i) test_triangle(i);
  };
  struct Entry {
    int node;
    double d2;
  };
  Entry stack[kStackSize];
  int size = 0;
  if (root_.count > 0) {
    test_leaf(root_);
  } else {
    stack[size++] = {root_.index, SquaredDistanceToBox(query, root_.lower, root_.upper)};
  }
  while (size > 0) {
    const Entry entry = stack[--size];
    if (entry.d2 >= bound2) continue;
    const Node& node = nodes_[static_cast<size_t>(entry.node)];
    const double d2[2] = {
        SquaredDistanceToBox(query, node.children[0].lower, node.children[0].upper),
        SquaredDistanceToBox(query, node.children[1].lower, node.children[1].upper)};
    const int near = d2[0] <= d2[1] ? 0 : 1;
    const int far = 1 - near;
    // Push the far inner child first so that the near one is popped first.
    if (d2[far] < bound2 && node.children[far].count == 0) {
      stack[size++] = {node.children[far].index, d2[far]};
    }
    if (d2[near] < bound2) {
      if (node.children[near].count > 0) {
        test_leaf(node.children[near]);
      } else {
        stack[size++] = {node.children[near].index, d2[near]};
      }
    }
    if (d2[far] < bound2 && node.children[far].count > 0) test_leaf(node.children[far]);
  }
  if (best < 0) best_d2 = std::numeric_limits<double>::infinity();
}

void ClosestPointTree::Gathering::Add(double d2, int triangle, double bound2) {
  if (count == kMaxGathered) {
    // Full: drop what the bound has since excluded; still full, a wide patch is that near (an
    // outlier far off the skin) and there is no neighbourhood to be had.
    int kept = 0;
    for (int k = 0; k < count; ++k) {
      if (items[k].d2 < bound2) items[kept++] = items[k];
    }
    count = kept;
    if (count == kMaxGathered) {
      overflow = true;
      return;
    }
  }
  items[count++] = {d2, triangle};
}

void ClosestPointTree::Gather(Gathering& gathering, int best, double best_d2, double reach_mm,
                              Neighbourhood& neighbourhood) const {
  const double distance = std::sqrt(best_d2);
  const double bound = distance + gathering.margin;
  int count = 0;
  for (int k = 0; k < gathering.count; ++k) {
    if (gathering.items[k].d2 <= bound * bound) gathering.items[count++] = gathering.items[k];
  }
  if (gathering.overflow || count == 0) {
    // No certificate, but the nearest triangle is still a good hint for the next search.
    neighbourhood.reach_mm_ = -1;
    neighbourhood.count_ = 1;
    neighbourhood.triangles_[0] = best;
    return;
  }
  std::sort(gathering.items, gathering.items + count,
            [](const Gathering::Item& x, const Gathering::Item& y) {
              return x.d2 < y.d2 || (x.d2 == y.d2 && x.triangle < y.triangle);
            });
  neighbourhood.reach_mm_ = reach_mm;
  if (count > Neighbourhood::kCapacity) {
    // Keep the nearest kCapacity; they certify queries while d + 2 |q - c| stays below the
    // distance of the first one left out (less a margin for rounding).
    const double first_left_out = std::sqrt(gathering.items[Neighbourhood::kCapacity].d2);
    neighbourhood.reach_mm_ =
        std::min(reach_mm, (first_left_out - distance) / 2 - kRoundingMarginMm);
    count = Neighbourhood::kCapacity;
  }
  neighbourhood.count_ = count;
  for (int k = 0; k < count; ++k) {
    neighbourhood.triangles_[static_cast<size_t>(k)] = gathering.items[k].triangle;
  }
}

}  // namespace ostnav::registration
