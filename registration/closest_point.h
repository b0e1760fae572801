#pragma once
// The closest point on a triangle surface to a query point, exactly (on the triangles, not only
// at the vertices), with the triangle it lies on and that triangle's normal.
//
// ClosestPointTree is built once over the triangles of a mesh (an axis-aligned bounding-box tree,
// median split, a few triangles per leaf, each leaf also bounded by a flat cylinder about its mean
// normal, and surface cells: a hashed grid of cubes near the surface, each listing the triangles
// near it, which answer queries near the surface from one list without descending the tree) and
// then answers many queries; a query may pass a hint (the triangle found for a nearby point, e.g.
// the same point in the previous ICP iteration), whose distance bounds the search from the start,
// or a Neighbourhood gathered around an earlier query, which answers later queries close by
// without searching the tree, still exactly. The point-triangle distance is Ericson's
// Voronoi-region method (Real-Time Collision Detection, 2005, section 5.1.5). Everything is in the
// frame of the mesh, in millimetres.

#include "registration/triangle_mesh.h"

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <utility>
#include <vector>

namespace ostnav::registration {

// Which feature of a triangle (a, b, c) the closest point lies on.
enum class TriangleRegion : std::uint8_t {
  kFace,
  kEdgeAB,
  kEdgeBC,
  kEdgeCA,
  kVertexA,
  kVertexB,
  kVertexC,
};

struct PointOnTriangle {
  Eigen::Vector3d point;
  TriangleRegion region = TriangleRegion::kFace;
};

// The closest point to `p` on the triangle (a, b, c), including its edges and vertices. A
// zero-area triangle (collinear or coincident corners) is treated as the segments it reduces to.
PointOnTriangle ClosestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                       const Eigen::Vector3d& b, const Eigen::Vector3d& c);

struct SurfacePoint {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();   // on the surface, mm
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  // unit normal of the triangle (winding order);
                                                     // zero for a zero-area triangle
  int triangle = -1;                                 // index into TriangleMesh::triangles
  double distance_mm = 0;                            // |query - point|
};

class ClosestPointTree {
 public:
  // The triangles near an earlier query point c, which certify the answer for any later query q
  // closer than `reach_mm` to c: if d is the distance from c to the surface, the closest triangle
  // to q is at most d + |q - c| from q, hence at most d + 2 |q - c| < d + 2 reach from c, and every
  // triangle that near c is in the list. ICP asks about each collected point again and again as
  // the registration settles, each time moved a little: then a handful of exact point-triangle
  // tests replace the tree search. A default-constructed one holds nothing; one gathered by
  // another tree is ignored.
  class Neighbourhood {
   public:
    static constexpr int kCapacity = 24;
    Eigen::Vector3d center() const { return center_; }
    double reach_mm() const { return reach_mm_; }

   private:
    friend class ClosestPointTree;
    const ClosestPointTree* tree_ = nullptr;  // that gathered it
    Eigen::Vector3d center_ = Eigen::Vector3d::Zero();
    double reach_mm_ = -1;  // < 0: certifies nothing (count_ may still be 1: a hint)
    int count_ = 0;
    std::array<int, kCapacity> triangles_{};  // tree order, nearest to center_ first
  };

  // Copies the triangle geometry: the mesh need not outlive the tree. Throws RefusedInput for a
  // mesh without triangles or an invalid one (see MeshProblem).
  explicit ClosestPointTree(const TriangleMesh& mesh);

  // The closest surface point to `query` (throws RefusedInput if it is not finite). With several at
  // exactly the same distance, one of them.
  SurfacePoint Closest(const Eigen::Vector3d& query) const;
  // The same distance, found faster when `hint_triangle` (an index into the mesh's triangles, or
  // -1 for none) is at or near the answer.
  SurfacePoint Closest(const Eigen::Vector3d& query, int hint_triangle) const;
  // The same distance again. When `query` is within the reach of `neighbourhood`, from its
  // triangles alone; otherwise by a tree search (hinted by the neighbourhood's nearest triangle),
  // after which, if `gather_reach_mm` > 0, `neighbourhood` is gathered anew around `query` with a
  // reach of at most `gather_reach_mm` (less where more than kCapacity triangles are that near).
  SurfacePoint Closest(const Eigen::Vector3d& query, Neighbourhood& neighbourhood,
                       double gather_reach_mm) const;
  // The same, when the surface is within `max_distance_mm` of `query`; otherwise nothing (triangle
  // -1, distance infinite), found without searching farther, and `neighbourhood` is left as it was.
  // ICP ignores points beyond its gate: an outlier 20 mm off the skin costs as much as one on it.
  SurfacePoint ClosestWithin(const Eigen::Vector3d& query, double max_distance_mm,
                             Neighbourhood& neighbourhood, double gather_reach_mm) const;
  // For when any surface point nearly as near as the closest will do (ICP's first iterations,
  // whose steps are millimetres): a surface point at most (1 + relative_error) times as far from
  // `query` as the closest one, found with less searching (the search prunes at the distance found
  // so far divided by 1 + relative_error, as nanoflann's eps). Nothing if the surface is farther
  // than `max_distance_mm`. When `neighbourhood` certifies the query, its exact answer; otherwise
  // it is a hint in and, when something is found, the triangle found out (no gathering).
  // relative_error 0: ClosestWithin without gathering. Throws RefusedInput for a relative error
  // that is negative or not finite.
  SurfacePoint ApproximatelyClosestWithin(const Eigen::Vector3d& query, double max_distance_mm,
                                          double relative_error,
                                          Neighbourhood& neighbourhood) const;

  // Asks the memory system for the triangles of `neighbourhood` ahead of a Closest() with it (ICP
  // calls it for the next point while it answers this one): the queries wait mostly on memory.
  void Prefetch(const Neighbourhood& neighbourhood) const;
  // The same for a query that will search from its surface cell, in three stages a few queries
  // apart, each needing what the one before asked for: stage 1 asks for the cell's slot in the
  // hash table, stage 2 (reads the slot) for the cell's list of triangles, stage 3 (reads both)
  // for the balls and the first bytes of those triangles. ICP asks three, two and one queries
  // ahead. Any point may be passed (nothing is asked for one outside the cells, or not finite).
  void PrefetchCell(const Eigen::Vector3d& query, int stage) const;

  int triangle_count() const { return static_cast<int>(triangles_.size()); }

 private:
  // A subtree: its bounding box (float, rounded outwards, so it still encloses the triangles)
  // and either an inner node (count == 0, index into nodes_) or a leaf (count > 0 triangles,
  // index into leaves_). An inner node holds both children's boxes, so that deciding where to
  // descend reads one 64-byte node.
  struct Child {
    float lower[3];
    float upper[3];
    int index;
    int count;
  };
  struct Node {
    Child children[2];
  };
  // A leaf: its triangles (count from first, in tree order) and a flat cylinder that holds them,
  // about the leaf's mean normal: along the normal within [lower, upper] of `center`, across it
  // within `radius`. Far from the surface the box of a leaf on a slanted patch is a poor bound and
  // the balls of its triangles overlap the query's; the cylinder is tight. Rounded outwards.
  struct Leaf {
    double normal[3];  // unit; zero for a leaf of zero-area triangles (the cylinder is then void)
    float center[3];
    float lower, upper, radius;
    int first;
    int count;
  };
  // A ball around each triangle (float, radius rounded outwards): the distance to its centre
  // less the radius bounds the distance from below, read before the triangle itself.
  struct Sphere {
    float center[3];
    float radius;
  };
  static double SquaredDistanceToCenter(const Eigen::Vector3d& p, const Sphere& sphere) {
    const double dx = p.x() - sphere.center[0];
    const double dy = p.y() - sphere.center[1];
    const double dz = p.z() - sphere.center[2];
    return dx * dx + dy * dy + dz * dz;
  }
  struct Triangle {          // in tree order, so a leaf's triangles are contiguous in memory
    Eigen::Vector3d normal;  // unit, zero if degenerate: |normal.(p - a)| bounds the distance
    Eigen::Vector3d a, b, c;
    int mesh_index;
    bool degenerate;
  };

  // What a gathering search keeps: the triangles (tree order) within `margin` of the nearest
  // found so far, with their squared distances; overflow: more than fit.
  struct Gathering {
    static constexpr int kMaxGathered = 4 * Neighbourhood::kCapacity;
    double margin = 0;
    // Left uninitialised (no default member values): a search fills only what it uses, and
    // zeroing 1.5 kB per query costs about 1 % of an ICP registration.
    struct Item {
      double d2;
      int triangle;
    };
    Item items[kMaxGathered];
    int count = 0;
    bool overflow = false;
    void Add(double d2, int triangle, double bound2);
  };
  // Tree search for the nearest triangle (tree order) and its squared distance, among those
  // nearer than sqrt(max_d2) (none: best -1, best_d2 infinite); `best` in: a hint (tree order) or
  // -1. With `gathering`, also keeps the triangles near the nearest. `shrink` < 1 (without
  // gathering): once a triangle within sqrt(max_d2) is found, prunes at its distance times shrink,
  // so the one returned is at most 1 / shrink times as far as the nearest.
  void Search(const Eigen::Vector3d& query, double max_d2, double shrink, int& best,
              double& best_d2, Eigen::Vector3d& best_point, Gathering* gathering) const;
  // ClosestWithin and ApproximatelyClosestWithin, validated.
  SurfacePoint Find(const Eigen::Vector3d& query, double max_distance_mm, double shrink,
                    Neighbourhood& neighbourhood, double gather_reach_mm) const;
  // Squared distance from `query` to triangle i (tree order), and the closest point on it.
  double SquaredDistance(const Eigen::Vector3d& query, int i, Eigen::Vector3d& point) const;
  // `neighbourhood` (center and tree already set) from a gathering search's triangles.
  void Gather(Gathering& gathering, int best, double best_d2, double reach_mm,
              Neighbourhood& neighbourhood) const;
  SurfacePoint Answer(int best, double best_d2, const Eigen::Vector3d& best_point) const;
  static SurfacePoint Nothing();  // no triangle within the distance asked for

  // Surface cells: space cut into cubes of side cell_mm_ (cube (i, j, k) spans cell_origin_ +
  // [i, i + 1) cell_mm_ along x, and so on); a cube that the surface comes near lists every
  // triangle whose bounding box comes within cell_margin_mm_ of it. Every triangle that meets a
  // ball lying inside a cube grown by the margin is then on that cube's list: a query whose search
  // ball (the nearest distance found, plus any gathering margin) stays inside is answered from the
  // list alone, exactly. Near the skin, where ICP asks, that is one hash lookup and a few triangle
  // tests instead of a descent from the root.
  struct CellSlot {  // open addressing; count 0: empty
    std::uint64_t key = 0;
    int begin = 0;
    int count = 0;
  };
  void BuildCells(const std::vector<Eigen::Vector3d>& lower,
                  const std::vector<Eigen::Vector3d>& upper, double mean_edge_mm);
  // The cube holding `p` and its lower corner, or nullptr if no triangle is listed there.
  const CellSlot* FindCell(const Eigen::Vector3d& p, Eigen::Vector3d& cell_lower) const;
  // The key of the cube holding `p`; false if it is outside the keyed space (or not finite).
  bool CellKeyOf(const Eigen::Vector3d& p, std::uint64_t& key, Eigen::Vector3d& cell_lower) const;
  size_t CellSlotOf(std::uint64_t key) const;
  size_t CellHomeSlot(std::uint64_t key) const;  // where the probing for `key` starts

  static Leaf MakeLeaf(const std::vector<int>& order, int begin, int end,
                       const std::vector<Triangle>& unordered);
  // A lower bound of the squared distance from `query` to the triangles of `leaf`.
  static double LeafBound2(const Eigen::Vector3d& query, const Leaf& leaf);
  Child Build(std::vector<int>& order, std::vector<Eigen::Vector3d>& centroids, int begin, int end,
              const std::vector<Triangle>& unordered);

  Child root_;
  std::vector<Node> nodes_;
  std::vector<Leaf> leaves_;
  std::vector<Triangle> triangles_;  // tree order
  std::vector<int> tree_position_;   // mesh triangle index -> tree order
  std::vector<Sphere> spheres_;      // tree order

  double cell_mm_ = 1;
  double cell_per_mm_ = 1;  // 1 / cell_mm_
  double cell_margin_mm_ = 0;
  Eigen::Vector3d cell_origin_ = Eigen::Vector3d::Zero();
  std::vector<CellSlot> cell_slots_;  // a power of two of them, at most half full
  std::vector<int> cell_triangles_;   // tree order, grouped by cube
};

}  // namespace ostnav::registration
