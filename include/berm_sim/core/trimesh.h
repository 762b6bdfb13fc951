// Triangle mesh collision shape with a bounding-volume hierarchy.
//
// The mesh is stored in its own (body) frame as flat vertex/index arrays.
// Sphere queries transform the sphere into the mesh frame, walk the BVH and
// return one contact per touched triangle feature, with contacts that share a
// vertex or an edge (same closest feature, same normal) merged so that a
// sphere resting on a flat, finely triangulated floor gets one contact.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "berm_sim/core/collide.h"
#include "berm_sim/core/math.h"

namespace berm_sim {

class TriMesh {
 public:
  TriMesh() = default;
  /// vertices: (nv x 3) flat xyz; indices: (nt x 3) flat vertex indices.
  /// Throws std::invalid_argument naming the problem for out-of-range
  /// indices, non-finite vertices, degenerate (zero-area) triangles or an
  /// array length that is not a multiple of 3.
  TriMesh(std::vector<double> vertices, std::vector<std::uint32_t> indices);

  std::size_t numVertices() const { return vertices_.size() / 3; }
  std::size_t numTriangles() const { return indices_.size() / 3; }
  Vec3 vertex(std::size_t i) const { return Vec3(vertices_[3 * i], vertices_[3 * i + 1], vertices_[3 * i + 2]); }
  const std::vector<double>& vertices() const { return vertices_; }     // (nv x 3)
  const std::vector<std::uint32_t>& indices() const { return indices_; }  // (nt x 3)
  const Aabb& localBounds() const { return bounds_; }

  /// Sphere (A, world centre c, radius r) against this mesh (B) placed at
  /// `pose`. Writes at most max_out contacts (deepest first) and returns how
  /// many. Normals point from the mesh towards the sphere.
  /// Triangles are two-sided (the normal follows the centre's side); a
  /// centre on the surface takes the triangle's winding normal. Reports
  /// features closer than r + margin; edge/vertex contacts that are no local
  /// minimum of the distance (a neighbour sharing the feature is closer) are
  /// dropped. At most 64 triangles are considered per call (the deepest).
  int collideSphere(const Vec3& c, double r, const Pose& pose, double margin, ContactPoint* out,
                    int max_out) const;

  /// Indices of triangles whose bounds overlap the local-frame box `q`
  /// (replaces `result`'s contents; sorted ascending).
  void queryTriangles(const Aabb& q, std::vector<std::uint32_t>& result) const;

 private:
  struct Node {
    Aabb box;
    std::int32_t left = -1;   // child index, or -1 for a leaf
    std::int32_t right = -1;
    std::uint32_t first = 0;  // leaf: first entry in tri_order_
    std::uint32_t count = 0;  // leaf: number of triangles
  };
  void build();
  /// collideSphere's first pass: each triangle's closest point to the
  /// mesh-frame centre p within `reach` (trimesh.cpp).
  struct SphereCandidates;
  void gatherSphereCandidates(const Vec3& p, double reach, double same_point_tol, SphereCandidates& out) const;

  std::vector<double> vertices_;
  std::vector<std::uint32_t> indices_;
  std::vector<Node> nodes_;
  std::vector<std::uint32_t> tri_order_;
  Aabb bounds_;
};

/// Closest point to p on triangle (a, b, c) (Ericson, Real-Time Collision
/// Detection, 5.1.5). `feature` receives 0..2 for vertices a,b,c, 3..5 for
/// edges ab,bc,ca, 6 for the face interior.
Vec3 closestPointOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c,
                            int* feature = nullptr);

/// Dynamic AABB tree (broad phase for the larger shapes: body parts, meshes,
/// boxes). Leaves carry a user id; queries return ids in a deterministic
/// order (sorted ascending).
class AabbTree {
 public:
  /// Rebuilds the tree over `boxes` (id = index in the vector), top-down
  /// median split on the longest axis. Empty (invalid) boxes never match.
  void build(const std::vector<Aabb>& boxes);
  void query(const Aabb& q, std::vector<std::uint32_t>& ids) const;
  /// All overlapping pairs (i < j), sorted. Not for concurrent calls on
  /// one tree (its scratch).
  void selfPairs(std::vector<std::pair<std::uint32_t, std::uint32_t>>& pairs) const;
  std::size_t size() const { return boxes_.size(); }

 private:
  struct Node {
    Aabb box;
    std::int32_t left = -1, right = -1;
    std::uint32_t first = 0, count = 0;
  };
  std::int32_t buildRange(std::uint32_t first, std::uint32_t count);
  std::vector<Aabb> boxes_;
  std::vector<std::uint32_t> order_;
  std::vector<Node> nodes_;
  /// selfPairs' stack of node pairs, kept so that a call allocates nothing
  /// once it has grown (so one tree is not for concurrent selfPairs calls).
  mutable std::vector<std::pair<std::int32_t, std::int32_t>> pending_;
};

}  // namespace berm_sim
