#pragma once
// The closest point on a triangle surface to a query point, exactly (on the triangles, not only
// at the vertices), with the triangle it lies on and that triangle's normal.
//
// ClosestPointTree is built once over the triangles of a mesh (an axis-aligned bounding-box tree,
// median split, a few triangles per leaf) and then answers many queries; a query may pass a hint
// (the triangle found for a nearby point, e.g. the same point in the previous ICP iteration),
// whose distance bounds the search from the start. The point-triangle distance is Ericson's
// Voronoi-region method (Real-Time Collision Detection, 2005, section 5.1.5). Everything is in the
// frame of the mesh, in millimetres.

#include "registration/triangle_mesh.h"

#include <Eigen/Core>

#include <cstdint>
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
  // Copies the triangle geometry: the mesh need not outlive the tree. Throws RefusedInput for a
  // mesh without triangles or an invalid one (see MeshProblem).
  explicit ClosestPointTree(const TriangleMesh& mesh);

  // The closest surface point to `query` (throws RefusedInput if it is not finite). With several at
  // exactly the same distance, one of them.
  SurfacePoint Closest(const Eigen::Vector3d& query) const;
  // The same distance, found faster when `hint_triangle` (an index into the mesh's triangles, or
  // -1 for none) is at or near the answer.
  SurfacePoint Closest(const Eigen::Vector3d& query, int hint_triangle) const;

  int triangle_count() const { return static_cast<int>(normals_.size()); }

 private:
  // A subtree: its bounding box (float, rounded outwards, so it still encloses the triangles)
  // and either an inner node (count == 0, index into nodes_) or a leaf (count triangles from
  // index, in tree order). An inner node holds both children's boxes, so that deciding where
  // to descend reads one 64-byte node.
  struct Child {
    float lower[3];
    float upper[3];
    int index;
    int count;
  };
  struct Node {
    Child children[2];
  };
  struct Triangle {          // in tree order, so a leaf's triangles are contiguous in memory
    Eigen::Vector3d normal;  // unit, zero if degenerate: |normal.(p - a)| bounds the distance
    Eigen::Vector3d a, b, c;
    int mesh_index;
    bool degenerate;
  };

  Child Build(std::vector<int>& order, std::vector<Eigen::Vector3d>& centroids, int begin, int end,
              const std::vector<Triangle>& unordered);

  Child root_;
  std::vector<Node> nodes_;
  std::vector<Triangle> triangles_;       // tree order
  std::vector<int> tree_position_;        // mesh triangle index -> tree order
  std::vector<Eigen::Vector3d> normals_;  // by mesh triangle index
};

}  // namespace ostnav::registration
