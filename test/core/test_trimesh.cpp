// Triangle mesh (validation, BVH, sphere contacts) and AABB-tree broad phase.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

#include "berm_sim/core/trimesh.h"

namespace berm_sim {
namespace {

::testing::AssertionResult vecNear(const Vec3& actual, const Vec3& expected, double tol) {
  if ((actual - expected).lpNorm<Eigen::Infinity>() <= tol) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << "got (" << actual.transpose() << "), expected (" << expected.transpose()
         << "), tolerance " << tol;
}

// Expects the constructor to throw std::invalid_argument whose message
// contains every one of `fragments`.
void expectRejected(std::vector<double> v, std::vector<std::uint32_t> idx,
                    std::initializer_list<const char*> fragments) {
  try {
    TriMesh mesh(std::move(v), std::move(idx));
    ADD_FAILURE() << "constructor accepted invalid input";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    for (const char* f : fragments)
      EXPECT_NE(what.find(f), std::string::npos) << "message \"" << what << "\" lacks \"" << f
                                                << "\"";
  }
}

// Unit cube [0,1]^3, vertex index = x + 2y + 4z, outward counter-clockwise
// winding. Each face is split along the diagonal through its vertices with
// the smallest and largest index, so the +z face's diagonal is x == y.
TriMesh unitCube() {
  std::vector<double> v;
  for (int i = 0; i < 8; ++i) {
    v.push_back(i & 1 ? 1.0 : 0.0);
    v.push_back(i & 2 ? 1.0 : 0.0);
    v.push_back(i & 4 ? 1.0 : 0.0);
  }
  std::vector<std::uint32_t> idx = {
      0, 2, 3, 0, 3, 1,  // -z
      4, 5, 7, 4, 7, 6,  // +z
      0, 1, 5, 0, 5, 4,  // -y
      2, 6, 7, 2, 7, 3,  // +y
      0, 4, 6, 0, 6, 2,  // -x
      1, 3, 7, 1, 7, 5,  // +x
  };
  return TriMesh(v, idx);
}

// n x n cells on [0, n*cell]^2 at z = 0, every cell split along the same
// diagonal, so each interior vertex is shared by exactly 6 triangles.
TriMesh floorGrid(int n, double cell) {
  std::vector<double> v;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      v.push_back(i * cell);
      v.push_back(j * cell);
      v.push_back(0.0);
    }
  std::vector<std::uint32_t> idx;
  auto id = [n](int i, int j) { return static_cast<std::uint32_t>(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      idx.insert(idx.end(), {id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      idx.insert(idx.end(), {id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return TriMesh(v, idx);
}

Pose skewedPose() {
  Pose pose;
  pose.pos = Vec3(-2.0, 0.5, 1.5);
  pose.rot = Quat(Eigen::AngleAxisd(1.1, Vec3(0.3, 1.0, -0.4).normalized()));
  return pose;
}

Vec3 triVertex(const TriMesh& m, std::size_t t, int k) { return m.vertex(m.indices()[3 * t + k]); }

// Independent reference for the closest point: the in-plane projection when
// it falls inside the triangle, else the best of the three edge segments.
Vec3 referenceClosest(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  auto on_segment = [&p](const Vec3& s, const Vec3& e) {
    const double t = std::clamp((p - s).dot(e - s) / (e - s).squaredNorm(), 0.0, 1.0);
    return Vec3(s + t * (e - s));
  };
  const Vec3 n = (b - a).cross(c - a).normalized();
  const Vec3 proj = p - n.dot(p - a) * n;
  const bool inside = (b - a).cross(proj - a).dot(n) >= 0 && (c - b).cross(proj - b).dot(n) >= 0 &&
                      (a - c).cross(proj - c).dot(n) >= 0;
  if (inside) return proj;
  Vec3 best = on_segment(a, b);
  for (const Vec3& q : {on_segment(b, c), on_segment(c, a)})
    if ((p - q).squaredNorm() < (p - best).squaredNorm()) best = q;
  return best;
}

// ------------------------------------------------------- closestPointOnTriangle

TEST(ClosestPointOnTriangle, EveryVoronoiRegionAndItsFeatureCode) {
  const Vec3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  struct Case {
    Vec3 p, expected;
    int feature;
  };
  const Case cases[] = {
      {Vec3(-1, -1, 1), a, 0},
      {Vec3(2, -0.5, 0.3), b, 1},
      {Vec3(-0.5, 2, 0), c, 2},
      {Vec3(0.5, -1, 1), Vec3(0.5, 0, 0), 3},
      {Vec3(1, 1, 0.5), Vec3(0.5, 0.5, 0), 4},
      {Vec3(-1, 0.5, -2), Vec3(0, 0.5, 0), 5},
      {Vec3(0.2, 0.3, 0.7), Vec3(0.2, 0.3, 0), 6},
      {Vec3(0.2, 0.3, -0.7), Vec3(0.2, 0.3, 0), 6},
  };
  for (const Case& k : cases) {
    int feature = -1;
    EXPECT_TRUE(vecNear(closestPointOnTriangle(k.p, a, b, c, &feature), k.expected, 1e-15))
        << "p = " << k.p.transpose();
    EXPECT_EQ(feature, k.feature) << "p = " << k.p.transpose();
  }
}

TEST(ClosestPointOnTriangle, MatchesReferenceOnRandomTriangles) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  auto rnd = [&] { return Vec3(u(rng), u(rng), u(rng)); };
  for (int trial = 0; trial < 5000; ++trial) {
    const Vec3 a = rnd(), b = rnd(), c = rnd(), p = 2.0 * rnd();
    const Vec3 got = closestPointOnTriangle(p, a, b, c);
    const Vec3 ref = referenceClosest(p, a, b, c);
    ASSERT_NEAR((p - got).norm(), (p - ref).norm(), 1e-9) << "trial " << trial;
    ASSERT_TRUE(vecNear(got, ref, 1e-6)) << "trial " << trial;
  }
}

TEST(ClosestPointOnTriangle, CollinearTriangleFallsBackToSegments) {
  const Vec3 got =
      closestPointOnTriangle(Vec3(0.5, 1, 0), Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(2, 0, 0));
  EXPECT_TRUE(vecNear(got, Vec3(0.5, 0, 0), 1e-15));
}

// ------------------------------------------------------------------ validation

TEST(TriMeshValidation, AcceptsValidMeshAndReportsBounds) {
  const TriMesh cube = unitCube();
  EXPECT_EQ(cube.numVertices(), 8u);
  EXPECT_EQ(cube.numTriangles(), 12u);
  EXPECT_TRUE(vecNear(cube.localBounds().lo, Vec3(0, 0, 0), 0.0));
  EXPECT_TRUE(vecNear(cube.localBounds().hi, Vec3(1, 1, 1), 0.0));
}

TEST(TriMeshValidation, RejectsIndexCountNotMultipleOfThree) {
  expectRejected({0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 1, 2, 0}, {"index count 4", "multiple of 3"});
}

TEST(TriMeshValidation, RejectsVertexArrayNotMultipleOfThree) {
  expectRejected({0, 0, 0, 1, 0, 0, 0, 1}, {0, 1, 2}, {"vertex array", "multiple of 3"});
}

TEST(TriMeshValidation, RejectsIndexOutOfRange) {
  expectRejected({0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0}, {0, 1, 2, 1, 3, 7},
                 {"triangle 1", "index 7", "out of range", "4 vertices"});
}

TEST(TriMeshValidation, RejectsNonFiniteVertex) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  expectRejected({0, 0, 0, 1, nan, 0, 0, 1, 0}, {0, 1, 2}, {"vertex 1", "non-finite"});
  expectRejected({0, 0, 0, 1, 0, 0, 0, 1, -inf}, {0, 1, 2}, {"vertex 2", "non-finite"});
}

TEST(TriMeshValidation, RejectsDegenerateTriangles) {
  // Collinear vertices, then a repeated index.
  expectRejected({0, 0, 0, 1, 0, 0, 2, 0, 0}, {0, 1, 2}, {"triangle 0", "degenerate"});
  expectRejected({0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 1, 2, 2, 2, 0}, {"triangle 1", "degenerate"});
}

TEST(TriMeshValidation, EmptyMeshCollidesWithNothing) {
  const TriMesh empty({}, {});
  ContactPoint c[4];
  EXPECT_EQ(empty.collideSphere(Vec3::Zero(), 1.0, Pose(), 0.1, c, 4), 0);
  std::vector<std::uint32_t> hits{42};
  empty.queryTriangles(Aabb{Vec3::Constant(-1), Vec3::Constant(1)}, hits);
  EXPECT_TRUE(hits.empty());
}

// ---------------------------------------------------------------- cube contacts

class TriMeshCubeTest : public ::testing::Test {
 protected:
  // Runs the query with a sphere placed in mesh-local coordinates.
  int collide(const Vec3& centre_local, double r, double margin, ContactPoint* out, int max_out) {
    return cube.collideSphere(pose.apply(centre_local), r, pose, margin, out, max_out);
  }
  // How many triangles the sphere (local centre) reaches: a test of merging
  // is only meaningful if several triangles are within reach.
  int trianglesWithinReach(const Vec3& centre_local, double reach) const {
    int n = 0;
    for (std::size_t t = 0; t < cube.numTriangles(); ++t) {
      const Vec3 q = closestPointOnTriangle(centre_local, triVertex(cube, t, 0),
                                            triVertex(cube, t, 1), triVertex(cube, t, 2));
      if ((q - centre_local).norm() < reach) ++n;
    }
    return n;
  }
  void expectSingleContact(const Vec3& centre_local, double r, const Vec3& closest_local,
                           int min_triangles) {
    ASSERT_GE(trianglesWithinReach(centre_local, r + resting_margin), min_triangles);
    ContactPoint c[8];
    ASSERT_EQ(collide(centre_local, r, resting_margin, c, 8), 1);
    const Vec3 offset = centre_local - closest_local;
    const Vec3 n = offset.normalized();
    EXPECT_NEAR(c[0].depth, r - offset.norm(), 1e-12);
    EXPECT_TRUE(vecNear(c[0].normal, pose.rot * n, 1e-12));
    EXPECT_TRUE(vecNear(c[0].point, pose.apply(0.5 * (closest_local + centre_local - r * n)),
                        1e-12));
  }

  TriMesh cube = unitCube();
  Pose pose = skewedPose();
  double resting_margin = 0.02;  // for expectSingleContact
};

TEST_F(TriMeshCubeTest, SphereOnFaceDiagonalMergesTheFacesTwoTriangles) {
  // Above the +z face centre, which lies on the shared diagonal.
  expectSingleContact(Vec3(0.5, 0.5, 1.25), 0.3, Vec3(0.5, 0.5, 1.0), 2);
}

TEST_F(TriMeshCubeTest, SphereOnFaceNearDiagonalIgnoresNeighbourTrianglesEdge) {
  // Projection inside one triangle; the other reaches the sphere only at
  // the shared diagonal, with a tilted normal that must not survive.
  expectSingleContact(Vec3(0.6, 0.45, 1.25), 0.3, Vec3(0.6, 0.45, 1.0), 2);
}

TEST_F(TriMeshCubeTest, SphereOnCubeEdge) {
  // Edge between vertices 6 (0,1,1) and 7 (1,1,1), shared by the +y and +z faces.
  expectSingleContact(Vec3(0.4, 1.2, 1.2), 0.3, Vec3(0.4, 1.0, 1.0), 2);
}

TEST_F(TriMeshCubeTest, SphereOnCubeVertex) {
  // Vertex 7 is shared by six triangles (two on each of +x, +y, +z).
  expectSingleContact(Vec3(1.15, 1.15, 1.15), 0.3, Vec3(1, 1, 1), 6);
}

TEST_F(TriMeshCubeTest, SeparatedWithinMarginAndBeyond) {
  ContactPoint c[4];
  ASSERT_EQ(collide(Vec3(0.3, 0.5, -0.31), 0.3, 0.02, c, 4), 1);
  EXPECT_NEAR(c[0].depth, -0.01, 1e-12);
  EXPECT_TRUE(vecNear(c[0].normal, pose.rot * Vec3(0, 0, -1), 1e-12));
  EXPECT_EQ(collide(Vec3(0.3, 0.5, -0.31), 0.3, 0.005, c, 4), 0);
}

TEST_F(TriMeshCubeTest, CentreExactlyOnFaceUsesTriangleNormal) {
  ContactPoint c[4];
  ASSERT_EQ(collide(Vec3(1.0, 0.3, 0.6), 0.1, 0.0, c, 4), 1);
  EXPECT_NEAR(c[0].depth, 0.1, 1e-12);
  EXPECT_TRUE(vecNear(c[0].normal, pose.rot * Vec3(1, 0, 0), 1e-12));
}

TEST_F(TriMeshCubeTest, CentreExactlyOnConvexEdgeKeepsBothFaceNormals) {
  // No offset direction exists, so each face contributes its own normal;
  // the two are distinct constraints, not duplicates to merge.
  ContactPoint c[8];
  ASSERT_EQ(collide(Vec3(0.4, 1.0, 1.0), 0.1, 0.0, c, 8), 2);
  EXPECT_NEAR(c[0].depth, 0.1, 1e-12);
  EXPECT_NEAR(c[1].depth, 0.1, 1e-12);
  const Vec3 n0 = pose.rot.conjugate() * c[0].normal, n1 = pose.rot.conjugate() * c[1].normal;
  EXPECT_TRUE(vecNear(n0 + n1, Vec3(0, 1, 1), 1e-12)) << n0.transpose() << " / " << n1.transpose();
}

TEST_F(TriMeshCubeTest, CentreExactlyOnVertexGivesOneContactPerFace) {
  ContactPoint c[8];
  ASSERT_EQ(collide(Vec3(1, 1, 1), 0.1, 0.0, c, 8), 3);
  Vec3 sum = Vec3::Zero();
  for (int i = 0; i < 3; ++i) sum += pose.rot.conjugate() * c[i].normal;
  EXPECT_TRUE(vecNear(sum, Vec3(1, 1, 1), 1e-12));
}

TEST_F(TriMeshCubeTest, ResultIsCappedAtMaxOutDeepestFirst) {
  // Inside the cube near a corner, 0.05 / 0.02 / 0.08 from the +x / +y / +z
  // faces. The mesh is two-sided, so each face pushes the centre away from
  // itself, i.e. inwards.
  ContactPoint c[8];
  const Vec3 centre(0.95, 0.98, 0.92);
  ASSERT_EQ(collide(centre, 0.1, 0.0, c, 8), 3);
  EXPECT_NEAR(c[0].depth, 0.1 - 0.02, 1e-12);
  EXPECT_NEAR(c[1].depth, 0.1 - 0.05, 1e-12);
  EXPECT_NEAR(c[2].depth, 0.1 - 0.08, 1e-12);
  ASSERT_EQ(collide(centre, 0.1, 0.0, c, 1), 1);
  EXPECT_NEAR(c[0].depth, 0.1 - 0.02, 1e-12);
  EXPECT_TRUE(vecNear(c[0].normal, pose.rot * Vec3(0, -1, 0), 1e-12));
  EXPECT_EQ(collide(centre, 0.1, 0.0, c, 0), 0);
}

// --------------------------------------------------------------- floor contacts

TEST(TriMeshFloor, SphereOnVertexSharedBySixTrianglesGivesOneContact) {
  const TriMesh floor = floorGrid(20, 0.1);
  const Vec3 vertex(1.0, 1.0, 0.0);  // grid vertex (10, 10)
  const Vec3 centre = vertex + Vec3(0, 0, 0.09);
  int touching = 0;
  for (std::size_t t = 0; t < floor.numTriangles(); ++t)
    for (int k = 0; k < 3; ++k)
      if ((triVertex(floor, t, k) - vertex).norm() < 1e-12) ++touching;
  ASSERT_EQ(touching, 6);

  ContactPoint c[8];
  ASSERT_EQ(floor.collideSphere(centre, 0.1, Pose(), 0.005, c, 8), 1);
  EXPECT_NEAR(c[0].depth, 0.01, 1e-12);
  EXPECT_TRUE(vecNear(c[0].normal, Vec3::UnitZ(), 1e-12));
  EXPECT_TRUE(vecNear(c[0].point, Vec3(1.0, 1.0, -0.005), 1e-12));
}

TEST(TriMeshFloor, SphereAnywhereOnFlatFloorGetsOneVerticalContact) {
  const TriMesh floor = floorGrid(20, 0.1);
  Pose pose;
  pose.pos = Vec3(5, -3, 0.4);
  pose.rot = Quat(Eigen::AngleAxisd(0.25, Vec3(1, 1, 0).normalized()));
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> along(0.3, 1.7), height(0.06, 0.11);
  const double r = 0.1, margin = 0.02;
  for (int trial = 0; trial < 3000; ++trial) {
    const Vec3 local(along(rng), along(rng), height(rng));
    ContactPoint c[8];
    ASSERT_EQ(floor.collideSphere(pose.apply(local), r, pose, margin, c, 8), 1)
        << "local centre " << local.transpose();
    EXPECT_NEAR(c[0].depth, r - local.z(), 1e-12);
    EXPECT_TRUE(vecNear(c[0].normal, pose.rot * Vec3::UnitZ(), 1e-12));
  }
}

// Same grid, shifted: coordinates near 1000 make rounding (and hence the
// point-coincidence tolerance) a thousand times coarser.
TriMesh shiftedFloorGrid(int n, double cell, const Vec3& origin) {
  const TriMesh base = floorGrid(n, cell);
  std::vector<double> v = base.vertices();
  for (std::size_t i = 0; i < v.size(); ++i) v[i] += origin[static_cast<int>(i % 3)];
  return TriMesh(v, base.indices());
}

TEST(TriMeshFloor, SphereAtAnyOffsetFromInternalEdgeOrVertexGetsOneContact) {
  // At lateral offset L from an internal edge the neighbour's ghost is only
  // ~L^2/(2h) further away than the true contact, and a few tolerances off a
  // vertex the fan's closest points form a chain of near-coincident points:
  // no offset, height, radius or coordinate magnitude may leave a second
  // contact.
  const Pose pose = skewedPose();
  const Vec3 diagonal_dir = Vec3(1, -1, 0).normalized();  // across the x == y diagonal
  for (const Vec3& origin : {Vec3(0, 0, 0), Vec3(1000, -500, 20)}) {
    const TriMesh floor = shiftedFloorGrid(20, 0.1, origin);
    for (double r : {0.1, 1.0}) {
      for (double h : {0.95 * r, 0.3 * r, 1e-6, 1e-7}) {
        for (double offset : {3e-2, 1e-3, 1e-5, 3e-7, 1e-8, 3e-9, 1.3e-9, 1e-10, 1e-13, 0.0,
                              -2e-9, -1e-6}) {
          // Across the grid line x = 0.7, across a cell diagonal, off a vertex.
          const Vec3 centres[] = {Vec3(0.7 + offset, 0.83, h),
                                  Vec3(Vec3(0.75, 0.75, h) + offset * diagonal_dir),
                                  Vec3(0.8 + offset, 0.8 + 2.5 * offset, h)};
          for (const Vec3& centre : centres) {
            const Vec3 local = origin + centre;
            ContactPoint c[8];
            ASSERT_EQ(floor.collideSphere(pose.apply(local), r, pose, 0.1 * r, c, 8), 1)
                << "centre " << centre.transpose() << " + origin " << origin.transpose()
                << ", r " << r << ", offset " << offset;
            EXPECT_NEAR(c[0].depth, r - h, 1e-9);
            EXPECT_TRUE(vecNear(c[0].normal, pose.rot * Vec3::UnitZ(), 1e-6));
          }
        }
      }
    }
  }
}

TEST(TriMeshFloor, MoreTrianglesInReachThanTheCandidateBufferStillGivesOneContact) {
  // 1 cm cells under a 10 cm sphere: hundreds of triangles are within reach.
  const TriMesh fine = floorGrid(100, 0.01);
  const Vec3 centre(0.503, 0.497, 0.05);
  int in_reach = 0;
  for (std::size_t t = 0; t < fine.numTriangles(); ++t) {
    const Vec3 q = closestPointOnTriangle(centre, triVertex(fine, t, 0), triVertex(fine, t, 1),
                                          triVertex(fine, t, 2));
    if ((q - centre).norm() < 0.11) ++in_reach;
  }
  ASSERT_GT(in_reach, 200);
  ContactPoint c[8];
  ASSERT_EQ(fine.collideSphere(centre, 0.1, Pose(), 0.01, c, 8), 1);
  EXPECT_NEAR(c[0].depth, 0.05, 1e-12);
  EXPECT_TRUE(vecNear(c[0].normal, Vec3::UnitZ(), 1e-12));
}

TEST(TriMeshFloor, SoupWithDuplicatedVerticesMergesGeometricallyAtAVertex) {
  // Same floor, but every triangle has its own vertex copies, so no
  // connectivity is available; the six copies of the vertex coincide.
  const TriMesh indexed = floorGrid(20, 0.1);
  std::vector<double> v;
  std::vector<std::uint32_t> idx;
  for (std::size_t t = 0; t < indexed.numTriangles(); ++t)
    for (int k = 0; k < 3; ++k) {
      const Vec3 p = triVertex(indexed, t, k);
      v.insert(v.end(), {p.x(), p.y(), p.z()});
      idx.push_back(static_cast<std::uint32_t>(idx.size()));
    }
  const TriMesh soup(v, idx);
  ContactPoint c[8];
  ASSERT_EQ(soup.collideSphere(Vec3(1.0, 1.0, 0.09), 0.1, Pose(), 0.005, c, 8), 1);
  EXPECT_NEAR(c[0].depth, 0.01, 1e-12);
  EXPECT_TRUE(vecNear(c[0].normal, Vec3::UnitZ(), 1e-12));
}

TEST(TriMeshFloor, ConcaveCornerKeepsOneContactPerWall) {
  // Floor z = 0 over x in [0, 2], wall x = 0 facing +x, sharing the y axis edge.
  const std::vector<double> v = {0, 0, 0, 2, 0, 0, 2, 2, 0, 0, 2, 0, 0, 0, 2, 0, 2, 2};
  const std::vector<std::uint32_t> idx = {0, 1, 2, 0, 2, 3, 0, 3, 5, 0, 5, 4};
  const TriMesh corner(v, idx);
  ContactPoint c[8];
  ASSERT_EQ(corner.collideSphere(Vec3(0.27, 0.8, 0.25), 0.3, Pose(), 0.0, c, 8), 2);
  EXPECT_NEAR(c[0].depth, 0.05, 1e-12);
  EXPECT_TRUE(vecNear(c[0].normal, Vec3::UnitZ(), 1e-12));
  EXPECT_NEAR(c[1].depth, 0.03, 1e-12);
  EXPECT_TRUE(vecNear(c[1].normal, Vec3::UnitX(), 1e-12));
}

// ------------------------------------------------------------- BVH correctness

// Triangle soup (no shared vertices, hence nothing to merge) scattered in a
// 10 m cube, large enough for a multi-level BVH.
TriMesh randomSoup(int num_triangles, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> where(0.0, 10.0), jitter(-0.6, 0.6);
  std::vector<double> v;
  std::vector<std::uint32_t> idx;
  for (int t = 0; t < num_triangles; ++t) {
    const Vec3 centre(where(rng), where(rng), where(rng));
    for (int k = 0; k < 3; ++k) {
      const Vec3 p = centre + Vec3(jitter(rng), jitter(rng), jitter(rng));
      v.insert(v.end(), {p.x(), p.y(), p.z()});
      idx.push_back(static_cast<std::uint32_t>(3 * t + k));
    }
  }
  return TriMesh(v, idx);
}

TEST(TriMeshBvh, QueryTrianglesEqualsBruteForce) {
  const TriMesh soup = randomSoup(1500, 3);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> where(-1.0, 11.0), size(0.0, 2.0);
  std::vector<std::uint32_t> got;
  std::size_t total = 0;
  for (int trial = 0; trial < 200; ++trial) {
    Aabb q;
    q.lo = Vec3(where(rng), where(rng), where(rng));
    q.hi = q.lo + Vec3(size(rng), size(rng), size(rng));
    soup.queryTriangles(q, got);
    std::vector<std::uint32_t> expected;
    for (std::uint32_t t = 0; t < soup.numTriangles(); ++t) {
      Aabb box;
      for (int k = 0; k < 3; ++k) box.grow(triVertex(soup, t, k));
      if (box.overlaps(q)) expected.push_back(t);
    }
    ASSERT_EQ(got, expected) << "trial " << trial;
    total += expected.size();
  }
  EXPECT_GT(total, 200u);  // the queries did hit triangles
}

TEST(TriMeshBvh, SphereContactsEqualBruteForce) {
  const TriMesh soup = randomSoup(1500, 9);
  const Pose pose = skewedPose();
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> where(0.0, 10.0), radius(0.05, 0.8);
  const double margin = 0.01;
  int with_contacts = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const Vec3 local(where(rng), where(rng), where(rng));
    const double r = radius(rng);
    std::vector<double> depths;
    for (std::size_t t = 0; t < soup.numTriangles(); ++t) {
      const Vec3 q = closestPointOnTriangle(local, triVertex(soup, t, 0), triVertex(soup, t, 1),
                                            triVertex(soup, t, 2));
      const double dist = (q - local).norm();
      if (dist < r + margin) depths.push_back(r - dist);
    }
    std::sort(depths.rbegin(), depths.rend());
    ASSERT_LT(depths.size(), 64u);
    ContactPoint c[64];
    const int n = soup.collideSphere(pose.apply(local), r, pose, margin, c, 64);
    ASSERT_EQ(n, static_cast<int>(depths.size())) << "trial " << trial;
    for (int i = 0; i < n; ++i) EXPECT_NEAR(c[i].depth, depths[i], 1e-12);
    if (n > 0) ++with_contacts;
  }
  EXPECT_GT(with_contacts, 30);
}

// -------------------------------------------------------------------- AabbTree

std::vector<Aabb> randomBoxes(int count, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> where(0.0, 10.0), half(0.05, 1.0);
  std::vector<Aabb> boxes(count);
  for (Aabb& b : boxes) {
    const Vec3 c(where(rng), where(rng), where(rng));
    const Vec3 h(half(rng), half(rng), half(rng));
    b.lo = c - h;
    b.hi = c + h;
  }
  return boxes;
}

TEST(AabbTreeTest, QueryEqualsBruteForceOn200RandomBoxes) {
  std::vector<Aabb> boxes = randomBoxes(200, 21);
  boxes[17] = Aabb();  // an empty box must never be reported
  AabbTree tree;
  tree.build(boxes);
  EXPECT_EQ(tree.size(), 200u);
  std::mt19937 rng(22);
  std::uniform_real_distribution<double> where(-1.0, 11.0), size(0.0, 3.0);
  std::vector<std::uint32_t> got;
  std::size_t total = 0;
  for (int trial = 0; trial < 500; ++trial) {
    Aabb q;
    q.lo = Vec3(where(rng), where(rng), where(rng));
    q.hi = q.lo + Vec3(size(rng), size(rng), size(rng));
    if (trial == 0) q = Aabb{Vec3::Constant(-100), Vec3::Constant(100)};
    tree.query(q, got);
    std::vector<std::uint32_t> expected;
    for (std::uint32_t i = 0; i < boxes.size(); ++i)
      if (boxes[i].overlaps(q)) expected.push_back(i);
    ASSERT_EQ(got, expected) << "trial " << trial;
    total += expected.size();
  }
  EXPECT_GT(total, 500u);
}

TEST(AabbTreeTest, SelfPairsEqualBruteForceOn200RandomBoxes) {
  for (unsigned seed : {31u, 32u, 33u}) {
    const std::vector<Aabb> boxes = randomBoxes(200, seed);
    AabbTree tree;
    tree.build(boxes);
    std::vector<std::pair<std::uint32_t, std::uint32_t>> got, expected;
    tree.selfPairs(got);
    for (std::uint32_t i = 0; i < boxes.size(); ++i)
      for (std::uint32_t j = i + 1; j < boxes.size(); ++j)
        if (boxes[i].overlaps(boxes[j])) expected.emplace_back(i, j);
    ASSERT_GT(expected.size(), 50u);
    EXPECT_EQ(got, expected) << "seed " << seed;
  }
}

TEST(AabbTreeTest, UnboundedBoxesPairWithEverything) {
  // Planes enter the broad phase as unbounded boxes, written either as
  // +-infinity or as huge finite values.
  std::vector<Aabb> boxes = randomBoxes(60, 41);
  const double inf = std::numeric_limits<double>::infinity();
  boxes[5] = Aabb{Vec3::Constant(-inf), Vec3::Constant(inf)};
  boxes[30] = Aabb{Vec3::Constant(-1e300), Vec3::Constant(1e300)};
  boxes[44] = Aabb{Vec3(-inf, -inf, -inf), Vec3(inf, inf, 0.5)};  // a half-space
  AabbTree tree;
  tree.build(boxes);
  std::vector<std::pair<std::uint32_t, std::uint32_t>> got, expected;
  tree.selfPairs(got);
  for (std::uint32_t i = 0; i < boxes.size(); ++i)
    for (std::uint32_t j = i + 1; j < boxes.size(); ++j)
      if (boxes[i].overlaps(boxes[j])) expected.emplace_back(i, j);
  EXPECT_EQ(got, expected);
  std::vector<std::uint32_t> ids;
  tree.query(Aabb{Vec3::Constant(20), Vec3::Constant(21)}, ids);
  EXPECT_EQ(ids, (std::vector<std::uint32_t>{5, 30}));
}

TEST(AabbTreeTest, CoincidentBoxesAndRebuild) {
  // Identical centroids defeat any positional split; the median still must
  // terminate and report every pair.
  std::vector<Aabb> same(9, Aabb{Vec3::Zero(), Vec3::Ones()});
  AabbTree tree;
  tree.build(same);
  std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs;
  tree.selfPairs(pairs);
  EXPECT_EQ(pairs.size(), 36u);
  EXPECT_TRUE(std::is_sorted(pairs.begin(), pairs.end()));

  tree.build({});
  EXPECT_EQ(tree.size(), 0u);
  tree.selfPairs(pairs);
  EXPECT_TRUE(pairs.empty());
  std::vector<std::uint32_t> ids{1};
  tree.query(Aabb{Vec3::Zero(), Vec3::Ones()}, ids);
  EXPECT_TRUE(ids.empty());
}

}  // namespace
}  // namespace berm_sim
