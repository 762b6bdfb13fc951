// Triangle mesh shape (BVH + sphere contacts) and the AABB-tree broad phase.
#include "berm_sim/core/trimesh.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace berm_sim {
namespace {

// Leaves of a few primitives: descending further costs more node tests than
// it saves primitive tests.
constexpr std::uint32_t kMaxLeafSize = 4;

// Median splits halve the primitive count at every level, so the depth is
// about log2(n / kMaxLeafSize) + 1 and a depth-first walk holds at most
// depth + 1 pending nodes. 64 covers any index space a uint32_t can address.
constexpr int kWalkStackSize = 64;

// Sphere-mesh candidates are gathered in a fixed buffer on the stack; a
// sphere touching more triangles than this keeps the deepest ones.
constexpr int kMaxCandidates = 64;

// Feature codes of closestPointOnTriangle.
constexpr int kFeatureVertexA = 0;
constexpr int kFeatureVertexB = 1;
constexpr int kFeatureVertexC = 2;
constexpr int kFeatureEdgeAB = 3;
constexpr int kFeatureEdgeBC = 4;
constexpr int kFeatureEdgeCA = 5;
constexpr int kFeatureFace = 6;

// Splits order[first, first+count) at its median along the longest axis of
// the primitives' centroids. Ties are broken by id so that the tree, and thus
// every query's traversal, is identical from run to run and platform to
// platform (std::nth_element's placement of equal keys is unspecified).
template <class CentroidOf>
std::uint32_t medianSplit(std::vector<std::uint32_t>& order, std::uint32_t first,
                          std::uint32_t count, const CentroidOf& centroid_of) {
  Aabb centroid_bounds;
  for (std::uint32_t i = first; i < first + count; ++i) centroid_bounds.grow(centroid_of(order[i]));
  int axis = 0;
  centroid_bounds.extent().maxCoeff(&axis);
  const std::uint32_t half = count / 2;
  auto begin = order.begin() + first;
  std::nth_element(begin, begin + half, begin + count,
                   [&](std::uint32_t a, std::uint32_t b) {
                     const double ka = centroid_of(a)[axis];
                     const double kb = centroid_of(b)[axis];
                     return ka < kb || (ka == kb && a < b);
                   });
  return half;
}

std::string describeVertex(const std::vector<double>& v, std::size_t i) {
  std::ostringstream s;
  s << "(" << v[3 * i] << ", " << v[3 * i + 1] << ", " << v[3 * i + 2] << ")";
  return s.str();
}

// Closest point on segment [a, b] to p, for the degenerate-triangle fallback.
Vec3 closestOnSegment(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double len2 = ab.squaredNorm();
  if (len2 <= 0.0) return a;
  const double t = std::clamp((p - a).dot(ab) / len2, 0.0, 1.0);
  return a + t * ab;
}

}  // namespace

// ------------------------------------------------------------------------
// closestPointOnTriangle
// ------------------------------------------------------------------------

// Voronoi-region walk of Ericson, "Real-Time Collision Detection" (2005),
// section 5.1.5 ("Closest Point on Triangle to Point"): test the vertex
// regions, then the edge regions, using only dot products of the edge
// vectors with p's offsets; whatever remains is the face interior, expressed
// in barycentric coordinates.
Vec3 closestPointOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c,
                            int* feature) {
  int region = kFeatureFace;
  Vec3 result;
  const Vec3 ab = b - a;
  const Vec3 ac = c - a;

  const Vec3 ap = p - a;
  const double ab_ap = ab.dot(ap);
  const double ac_ap = ac.dot(ap);
  const Vec3 bp = p - b;
  const double ab_bp = ab.dot(bp);
  const double ac_bp = ac.dot(bp);
  const Vec3 cp = p - c;
  const double ab_cp = ab.dot(cp);
  const double ac_cp = ac.dot(cp);
  // Unnormalised barycentric coordinates of p's projection onto the plane
  // (signed sub-triangle areas, scaled so that they sum to |ab x ac|^2).
  const double area_c = ab_ap * ac_bp - ab_bp * ac_ap;
  const double area_b = ab_cp * ac_ap - ab_ap * ac_cp;
  const double area_a = ab_bp * ac_cp - ab_cp * ac_bp;

  if (ab_ap <= 0.0 && ac_ap <= 0.0) {
    region = kFeatureVertexA;
    result = a;
  } else if (ab_bp >= 0.0 && ac_bp <= ab_bp) {
    region = kFeatureVertexB;
    result = b;
  } else if (area_c <= 0.0 && ab_ap >= 0.0 && ab_bp <= 0.0) {
    region = kFeatureEdgeAB;
    result = a + (ab_ap / (ab_ap - ab_bp)) * ab;
  } else if (ac_cp >= 0.0 && ab_cp <= ac_cp) {
    region = kFeatureVertexC;
    result = c;
  } else if (area_b <= 0.0 && ac_ap >= 0.0 && ac_cp <= 0.0) {
    region = kFeatureEdgeCA;
    result = a + (ac_ap / (ac_ap - ac_cp)) * ac;
  } else if (area_a <= 0.0 && (ac_bp - ab_bp) >= 0.0 && (ab_cp - ac_cp) >= 0.0) {
    region = kFeatureEdgeBC;
    const double along = (ac_bp - ab_bp) / ((ac_bp - ab_bp) + (ab_cp - ac_cp));
    result = b + along * (c - b);
  } else {
    const double total = area_a + area_b + area_c;
    if (total > 0.0) {
      result = a + (area_b / total) * ab + (area_c / total) * ac;
    } else {
      // Only reachable for collinear vertices (no face to project on), which
      // TriMesh rejects but a direct caller might pass: take the best edge.
      const Vec3 on_ab = closestOnSegment(p, a, b);
      const Vec3 on_bc = closestOnSegment(p, b, c);
      const Vec3 on_ca = closestOnSegment(p, c, a);
      const double d_ab = (p - on_ab).squaredNorm();
      const double d_bc = (p - on_bc).squaredNorm();
      const double d_ca = (p - on_ca).squaredNorm();
      if (d_ab <= d_bc && d_ab <= d_ca) {
        region = kFeatureEdgeAB;
        result = on_ab;
      } else if (d_bc <= d_ca) {
        region = kFeatureEdgeBC;
        result = on_bc;
      } else {
        region = kFeatureEdgeCA;
        result = on_ca;
      }
    }
  }
  if (feature) *feature = region;
  return result;
}

// ------------------------------------------------------------------------
// TriMesh
// ------------------------------------------------------------------------

TriMesh::TriMesh(std::vector<double> vertices, std::vector<std::uint32_t> indices)
    : vertices_(std::move(vertices)), indices_(std::move(indices)) {
  if (vertices_.size() % 3 != 0) {
    throw std::invalid_argument("TriMesh: vertex array length " +
                                std::to_string(vertices_.size()) +
                                " is not a multiple of 3 (x, y, z per vertex)");
  }
  if (indices_.size() % 3 != 0) {
    throw std::invalid_argument("TriMesh: index count " + std::to_string(indices_.size()) +
                                " is not a multiple of 3 (three vertices per triangle)");
  }
  const std::size_t nv = numVertices();
  for (std::size_t i = 0; i < nv; ++i) {
    if (!vertex(i).allFinite()) {
      throw std::invalid_argument("TriMesh: vertex " + std::to_string(i) +
                                  " has a non-finite coordinate " +
                                  describeVertex(vertices_, i));
    }
  }
  const std::size_t nt = numTriangles();
  for (std::size_t t = 0; t < nt; ++t) {
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t idx = indices_[3 * t + k];
      if (idx >= nv) {
        throw std::invalid_argument("TriMesh: triangle " + std::to_string(t) +
                                    " has vertex index " + std::to_string(idx) +
                                    " out of range (mesh has " + std::to_string(nv) +
                                    " vertices)");
      }
    }
    const Vec3 a = vertex(indices_[3 * t]);
    const Vec3 b = vertex(indices_[3 * t + 1]);
    const Vec3 c = vertex(indices_[3 * t + 2]);
    // Relative test: a sliver whose area is at rounding level compared with
    // its edges has no reliable normal, whatever the mesh's absolute scale.
    const double longest2 =
        std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
    const double twice_area = (b - a).cross(c - a).norm();
    if (!(twice_area > 1e-12 * longest2)) {
      throw std::invalid_argument("TriMesh: triangle " + std::to_string(t) + " (vertices " +
                                  std::to_string(indices_[3 * t]) + ", " +
                                  std::to_string(indices_[3 * t + 1]) + ", " +
                                  std::to_string(indices_[3 * t + 2]) +
                                  ") is degenerate (zero area)");
    }
  }
  build();
}

void TriMesh::build() {
  nodes_.clear();
  tri_order_.clear();
  bounds_ = Aabb();
  const std::uint32_t nt = static_cast<std::uint32_t>(numTriangles());
  if (nt == 0) return;

  std::vector<Aabb> tri_boxes(nt);
  std::vector<Vec3> centroids(nt);
  for (std::uint32_t t = 0; t < nt; ++t) {
    Aabb box;
    for (int k = 0; k < 3; ++k) box.grow(vertex(indices_[3 * t + k]));
    tri_boxes[t] = box;
    centroids[t] = box.center();
    bounds_.grow(box);
  }
  tri_order_.resize(nt);
  std::iota(tri_order_.begin(), tri_order_.end(), 0u);
  nodes_.reserve(2 * ((nt + kMaxLeafSize - 1) / kMaxLeafSize));

  auto centroid_of = [&](std::uint32_t t) -> const Vec3& { return centroids[t]; };

  // Iterative build: the node is created when its parent splits, then filled
  // in when popped, so children indices are known before descending.
  nodes_.emplace_back();
  nodes_[0].first = 0;
  nodes_[0].count = nt;
  std::vector<std::int32_t> pending{0};
  while (!pending.empty()) {
    const std::int32_t index = pending.back();
    pending.pop_back();
    const std::uint32_t first = nodes_[index].first;
    const std::uint32_t count = nodes_[index].count;
    Aabb box;
    for (std::uint32_t i = first; i < first + count; ++i) box.grow(tri_boxes[tri_order_[i]]);
    nodes_[index].box = box;
    if (count <= kMaxLeafSize) continue;

    const std::uint32_t half = medianSplit(tri_order_, first, count, centroid_of);
    const auto left = static_cast<std::int32_t>(nodes_.size());
    nodes_.emplace_back();
    nodes_.emplace_back();
    nodes_[left].first = first;
    nodes_[left].count = half;
    nodes_[left + 1].first = first + half;
    nodes_[left + 1].count = count - half;
    Node& parent = nodes_[index];
    parent.left = left;
    parent.right = left + 1;
    parent.count = 0;  // interior nodes own no triangles directly
    pending.push_back(left + 1);
    pending.push_back(left);
  }
}

void TriMesh::queryTriangles(const Aabb& q, std::vector<std::uint32_t>& result) const {
  result.clear();
  if (nodes_.empty()) return;
  std::int32_t stack[kWalkStackSize];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    if (!node.box.overlaps(q)) continue;
    if (node.left < 0) {
      for (std::uint32_t i = node.first; i < node.first + node.count; ++i) {
        const std::uint32_t t = tri_order_[i];
        Aabb box;
        for (int k = 0; k < 3; ++k) box.grow(vertex(indices_[3 * t + k]));
        if (box.overlaps(q)) result.push_back(t);
      }
    } else {
      stack[top++] = node.right;
      stack[top++] = node.left;
    }
  }
  std::sort(result.begin(), result.end());
}

namespace {

// One triangle's closest approach to the sphere centre, in the mesh frame.
struct SphereCandidate {
  Vec3 closest;
  Vec3 normal;  // unit, from the mesh towards the centre
  double dist;
  std::uint32_t triangle;
  int feature;
};

// Vertex indices spanned by a closest-point feature (1 for a vertex, 2 for an
// edge, 3 for the face); returns how many were written.
int featureVertices(const std::uint32_t* tri, int feature, std::uint32_t out[3]) {
  switch (feature) {
    case kFeatureVertexA: out[0] = tri[0]; return 1;
    case kFeatureVertexB: out[0] = tri[1]; return 1;
    case kFeatureVertexC: out[0] = tri[2]; return 1;
    case kFeatureEdgeAB: out[0] = tri[0]; out[1] = tri[1]; return 2;
    case kFeatureEdgeBC: out[0] = tri[1]; out[1] = tri[2]; return 2;
    case kFeatureEdgeCA: out[0] = tri[2]; out[1] = tri[0]; return 2;
    default: out[0] = tri[0]; out[1] = tri[1]; out[2] = tri[2]; return 3;
  }
}

bool triangleHasVertex(const std::uint32_t* tri, std::uint32_t v) {
  return tri[0] == v || tri[1] == v || tri[2] == v;
}

}  // namespace

// The candidates of one sphere query: every triangle's closest point within
// reach, at most kMaxCandidates (the deepest).
struct TriMesh::SphereCandidates {
  SphereCandidate found[kMaxCandidates];
  int size = 0;

  void offer(const SphereCandidate& cand) {
    if (size < kMaxCandidates) {
      found[size++] = cand;
      return;
    }
    // Keep the deepest: a ghost is only ever betrayed, and a duplicate only
    // ever merged, by a candidate at least as close (up to rounding), which
    // is then retained too, so the filtering below stays exact for
    // everything kept.
    int shallowest = 0;
    for (int k = 1; k < size; ++k)
      if (found[k].dist > found[shallowest].dist) shallowest = k;
    if (cand.dist < found[shallowest].dist) found[shallowest] = cand;
  }
};

void TriMesh::gatherSphereCandidates(const Vec3& p, double reach, double same_point_tol,
                                     SphereCandidates& out) const {
  const double reach2 = reach * reach;
  Aabb query;
  query.lo = p.array() - reach;
  query.hi = p.array() + reach;
  std::int32_t stack[kWalkStackSize];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    if (!node.box.overlaps(query)) continue;
    if (node.left >= 0) {
      stack[top++] = node.right;
      stack[top++] = node.left;
      continue;
    }
    for (std::uint32_t i = node.first; i < node.first + node.count; ++i) {
      const std::uint32_t t = tri_order_[i];
      const std::uint32_t* tri = &indices_[3 * t];
      const Vec3 a = vertex(tri[0]);
      const Vec3 b = vertex(tri[1]);
      const Vec3 v2 = vertex(tri[2]);
      // Triangle-box reject first: a handful of min/max against a few dozen
      // flops for the closest point.
      const Vec3 tri_lo = a.cwiseMin(b).cwiseMin(v2);
      const Vec3 tri_hi = a.cwiseMax(b).cwiseMax(v2);
      if ((tri_lo.array() > query.hi.array()).any() || (tri_hi.array() < query.lo.array()).any())
        continue;

      int feature = kFeatureFace;
      const Vec3 closest = closestPointOnTriangle(p, a, b, v2, &feature);
      const Vec3 d = p - closest;
      const double dist2 = d.squaredNorm();
      if (!(dist2 < reach2)) continue;

      SphereCandidate cand;
      cand.closest = closest;
      cand.dist = std::sqrt(dist2);
      cand.triangle = t;
      cand.feature = feature;
      if (cand.dist > same_point_tol) {
        cand.normal = d / cand.dist;
      } else {
        // Centre on the surface: the offset has no direction, the face
        // (by its winding) does.
        cand.normal = (b - a).cross(v2 - a).normalized();
      }
      out.offer(cand);
    }
  }
}

namespace {

// Two closest points from different triangles that agree to rounding level
// are the same mesh point; the level is set by the coordinates' magnitude,
// not just the mesh size, because rounding is relative.
struct SamePoint {
  double tol, tol2;
  SamePoint(const Aabb& bounds, double r) {
    const double scale = std::max({bounds.lo.cwiseAbs().maxCoeff(), bounds.hi.cwiseAbs().maxCoeff(),
                                   bounds.extent().norm(), r});
    tol = 1e-9 * scale;
    tol2 = tol * tol;
  }
};

constexpr double kSameNormalCos = 1.0 - 1e-6;

// Candidates linked into clusters (union-find); the root of a cluster is its
// smallest index, i.e. its deepest member.
struct Clusters {
  std::int8_t parent[kMaxCandidates];
  explicit Clusters(int n) {
    for (int i = 0; i < n; ++i) parent[i] = static_cast<std::int8_t>(i);
  }
  int root(int i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  }
  void link(int i, int j) {
    const int ri = root(i), rj = root(j);
    // The smaller index (the deeper candidate) becomes the root.
    parent[std::max(ri, rj)] = static_cast<std::int8_t>(std::min(ri, rj));
  }
};

Vec3 triangleNormal(const TriMesh& mesh, std::uint32_t t) {
  const std::uint32_t* tri = &mesh.indices()[3 * t];
  const Vec3 a = mesh.vertex(tri[0]);
  return Vec3((mesh.vertex(tri[1]) - a).cross(mesh.vertex(tri[2]) - a).normalized());
}

bool nearPoints(const SphereCandidate* found, int i, int j, const SamePoint& same) {
  return (found[i].closest - found[j].closest).squaredNorm() <= same.tol2;
}

// Deepest first; triangle index breaks ties so the output is reproducible
// regardless of BVH layout.
void sortDeepestFirst(SphereCandidate* found, int n) {
  std::sort(found, found + n, [](const SphereCandidate& x, const SphereCandidate& y) {
    return x.dist < y.dist || (x.dist == y.dist && x.triangle < y.triangle);
  });
}

// 1. Duplicates. One mesh point reached from several triangles (a vertex
//    from its fan, an edge from both sides, vertex copies in a soup) with
//    one normal is one contact. Points within same_point_tol with equal
//    normals are linked and the links closed transitively: a tolerance test
//    alone is not transitive, and a sphere a few tol from a vertex sees a
//    chain of such points (vertex, edge points, face point) whose ends are
//    just over tol apart.
void clusterDuplicates(const TriMesh& mesh, const SphereCandidate* found, int n, const SamePoint& same,
                       Clusters& clusters) {
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      if (found[j].dist > found[i].dist + same.tol) break;  // sorted: too far from here on
      if (!nearPoints(found, i, j, same)) continue;
      // Off the surface, normals of coinciding points differ only by
      // rounding amplified by 1/dist. A centre on the surface takes the
      // triangles' own normals, and those are what tell a crease (two
      // genuine contacts) from a flat joint; comparing them also when only
      // one of the pair is on the surface keeps that boundary seamless.
      const bool off_surface = found[i].dist > same.tol && found[j].dist > same.tol;
      if (off_surface ||
          triangleNormal(mesh, found[i].triangle).dot(triangleNormal(mesh, found[j].triangle)) >= kSameNormalCos)
        clusters.link(i, j);
    }
}

// 2. Ghosts. An edge or vertex candidate i is a ghost when the triangle of
//    a candidate j from another cluster contains that feature (by vertex
//    indices, i.e. the mesh connectivity), hence contains q_i, but has its
//    closest point q_j elsewhere. Squared distance to a triangle is strictly
//    convex, so q_j is then strictly closer and the distance decreases from
//    q_i into j's triangle: q_i is no local minimum of the distance to the
//    mesh, and its tilted normal would push the sphere sideways (a floor's
//    internal edges). Points are compared rather than distances on purpose:
//    at lateral offset L from an internal edge the ghost is only ~L^2/(2h)
//    further away than the true contact, below any distance tolerance while
//    the points still differ.
void markGhosts(const TriMesh& mesh, const SphereCandidate* found, int n, const SamePoint& same,
                Clusters& clusters, bool* ghost) {
  const std::uint32_t* indices = mesh.indices().data();
  for (int i = 0; i < n; ++i) {
    ghost[i] = false;
    const SphereCandidate& ci = found[i];
    if (ci.feature == kFeatureFace) continue;  // a face point is a local minimum
    std::uint32_t shared[3];
    const int num_shared = featureVertices(&indices[3 * ci.triangle], ci.feature, shared);
    for (int j = 0; j < n && !ghost[i]; ++j) {
      // A triangle containing q_i is at most rounding further away than q_i;
      // the list is sorted, so none can follow.
      if (found[j].dist > ci.dist + same.tol) break;
      if (j == i || nearPoints(found, i, j, same) || clusters.root(i) == clusters.root(j)) continue;
      const std::uint32_t* other = &indices[3 * found[j].triangle];
      bool contains_feature = true;
      for (int k = 0; k < num_shared; ++k)
        contains_feature = contains_feature && triangleHasVertex(other, shared[k]);
      ghost[i] = contains_feature;
    }
  }
}

// 3. One contact per cluster that has a non-ghost member (a cluster with a
//    face member always has), represented by its deepest such member.
void chooseContacts(int n, const bool* ghost, Clusters& clusters, bool* chosen) {
  bool cluster_done[kMaxCandidates] = {};
  bool any_chosen = false;
  for (int i = 0; i < n; ++i) {
    chosen[i] = false;
    if (ghost[i] || cluster_done[clusters.root(i)]) continue;
    cluster_done[clusters.root(i)] = true;
    chosen[i] = any_chosen = true;
  }
  // The deepest candidate is the global minimum of the distance, a genuine
  // contact; only a pathological rounding loop in the ghost test could have
  // dropped every cluster.
  if (!any_chosen) chosen[0] = true;
}

// The chosen candidates as contacts in the world frame, deepest first: the
// point midway between the mesh point and the sphere's surface.
int writeContacts(const SphereCandidate* found, int n, const bool* chosen, const Vec3& p, double r,
                  const Pose& pose, ContactPoint* out, int max_out) {
  int written = 0;
  for (int i = 0; i < n && written < max_out; ++i) {
    if (!chosen[i]) continue;
    const SphereCandidate& ci = found[i];
    const Vec3 sphere_surface = p - r * ci.normal;
    ContactPoint& contact = out[written++];
    contact.point = pose.apply(0.5 * (ci.closest + sphere_surface));
    contact.normal = pose.rot * ci.normal;
    contact.depth = r - ci.dist;
  }
  return written;
}

}  // namespace

int TriMesh::collideSphere(const Vec3& c, double r, const Pose& pose, double margin,
                           ContactPoint* out, int max_out) const {
  if (max_out <= 0 || nodes_.empty()) return 0;
  const Vec3 p = pose.applyInverse(c);
  const SamePoint same(bounds_, r);
  SphereCandidates cands;
  gatherSphereCandidates(p, r + margin, same.tol, cands);
  const int n = cands.size;
  if (n == 0) return 0;
  sortDeepestFirst(cands.found, n);
  Clusters clusters(n);
  clusterDuplicates(*this, cands.found, n, same, clusters);
  bool ghost[kMaxCandidates];
  markGhosts(*this, cands.found, n, same, clusters, ghost);
  bool chosen[kMaxCandidates];
  chooseContacts(n, ghost, clusters, chosen);
  return writeContacts(cands.found, n, chosen, p, r, pose, out, max_out);
}

// ------------------------------------------------------------------------
// AabbTree
// ------------------------------------------------------------------------

void AabbTree::build(const std::vector<Aabb>& boxes) {
  boxes_ = boxes;
  order_.clear();
  nodes_.clear();
  // Empty or NaN boxes overlap nothing (Aabb::overlaps is false for them)
  // and their centroids would poison the median ordering, so they stay out.
  for (std::uint32_t i = 0; i < boxes_.size(); ++i)
    if (boxes_[i].valid()) order_.push_back(i);
  if (order_.empty()) return;
  nodes_.reserve(2 * ((order_.size() + kMaxLeafSize - 1) / kMaxLeafSize));
  buildRange(0, static_cast<std::uint32_t>(order_.size()));
}

std::int32_t AabbTree::buildRange(std::uint32_t first, std::uint32_t count) {
  const auto index = static_cast<std::int32_t>(nodes_.size());
  nodes_.emplace_back();
  Aabb box;
  for (std::uint32_t i = first; i < first + count; ++i) box.grow(boxes_[order_[i]]);
  nodes_[index].box = box;
  if (count <= kMaxLeafSize) {
    nodes_[index].first = first;
    nodes_[index].count = count;
    return index;
  }
  // Unbounded boxes (planes, given as +-inf) have no centre; a NaN key would
  // break the strict weak ordering the median selection relies on.
  const std::uint32_t half = medianSplit(order_, first, count, [this](std::uint32_t id) {
    const Vec3 centre = boxes_[id].center();
    return Vec3(centre.array().isNaN().select(0.0, centre.array()));
  });
  // Recursion depth is ~log2(count): median splits keep the tree balanced.
  const std::int32_t left = buildRange(first, half);
  const std::int32_t right = buildRange(first + half, count - half);
  nodes_[index].left = left;  // re-index: emplace_back may have reallocated
  nodes_[index].right = right;
  return index;
}

void AabbTree::query(const Aabb& q, std::vector<std::uint32_t>& ids) const {
  ids.clear();
  if (nodes_.empty()) return;
  std::int32_t stack[kWalkStackSize];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    if (!node.box.overlaps(q)) continue;
    if (node.left < 0) {
      for (std::uint32_t i = node.first; i < node.first + node.count; ++i)
        if (boxes_[order_[i]].overlaps(q)) ids.push_back(order_[i]);
    } else {
      stack[top++] = node.right;
      stack[top++] = node.left;
    }
  }
  std::sort(ids.begin(), ids.end());
}

void AabbTree::selfPairs(std::vector<std::pair<std::uint32_t, std::uint32_t>>& pairs) const {
  pairs.clear();
  if (nodes_.empty()) return;
  auto add_pair = [&pairs](std::uint32_t a, std::uint32_t b) {
    pairs.emplace_back(std::min(a, b), std::max(a, b));
  };

  // Simultaneous descent over (node, node) pairs. A node paired with itself
  // expands to its two children with themselves and with each other, so
  // every unordered pair of leaves is visited exactly once and no dedup is
  // needed.
  std::vector<std::pair<std::int32_t, std::int32_t>>& pending = pending_;
  pending.assign(1, {0, 0});
  while (!pending.empty()) {
    const auto [ia, ib] = pending.back();
    pending.pop_back();
    const Node& a = nodes_[ia];
    const Node& b = nodes_[ib];
    if (ia == ib) {
      if (a.left < 0) {
        for (std::uint32_t i = a.first; i < a.first + a.count; ++i)
          for (std::uint32_t j = i + 1; j < a.first + a.count; ++j)
            if (boxes_[order_[i]].overlaps(boxes_[order_[j]])) add_pair(order_[i], order_[j]);
      } else {
        pending.emplace_back(a.left, a.left);
        pending.emplace_back(a.right, a.right);
        pending.emplace_back(a.left, a.right);
      }
      continue;
    }
    if (!a.box.overlaps(b.box)) continue;
    const bool a_leaf = a.left < 0;
    const bool b_leaf = b.left < 0;
    if (a_leaf && b_leaf) {
      for (std::uint32_t i = a.first; i < a.first + a.count; ++i)
        for (std::uint32_t j = b.first; j < b.first + b.count; ++j)
          if (boxes_[order_[i]].overlaps(boxes_[order_[j]])) add_pair(order_[i], order_[j]);
    } else if (b_leaf || (!a_leaf && a.box.extent().sum() >= b.box.extent().sum())) {
      // Split the bigger box: it is the one whose children can separate.
      pending.emplace_back(a.left, ib);
      pending.emplace_back(a.right, ib);
    } else {
      pending.emplace_back(ia, b.left);
      pending.emplace_back(ia, b.right);
    }
  }
  std::sort(pairs.begin(), pairs.end());
}

}  // namespace berm_sim
