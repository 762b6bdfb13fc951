// Analytic checks of the primitive narrow phase (collide.h).
#include <gtest/gtest.h>

#include <cmath>

#include "berm_sim/core/collide.h"

namespace berm_sim {
namespace {

constexpr double kTol = 1e-12;
const double kPi = std::acos(-1.0);

::testing::AssertionResult vecNear(const Vec3& actual, const Vec3& expected, double tol) {
  if ((actual - expected).lpNorm<Eigen::Infinity>() <= tol) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << "got (" << actual.transpose() << "), expected (" << expected.transpose()
         << "), tolerance " << tol;
}

// A generic orientation and offset so that local-frame mistakes (forgetting
// to rotate a normal, mixing up apply/applyInverse) show up in world values.
Pose skewedPose() {
  Pose pose;
  pose.pos = Vec3(0.7, -1.3, 2.1);
  pose.rot = Quat(Eigen::AngleAxisd(0.9, Vec3(1.0, -2.0, 0.5).normalized()));
  return pose;
}

Quat rotZ(double angle) { return Quat(Eigen::AngleAxisd(angle, Vec3::UnitZ())); }

// ---------------------------------------------------------------- sphere-sphere

TEST(CollideSphereSphere, OverlapGivesDepthNormalFromBToAAndMidpoint) {
  ContactPoint c;
  ASSERT_EQ(collideSphereSphere(Vec3(0, 0, 0), 1.0, Vec3(1.5, 0, 0), 1.0, 0.0, &c), 1);
  EXPECT_NEAR(c.depth, 0.5, kTol);
  EXPECT_TRUE(vecNear(c.normal, Vec3(-1, 0, 0), kTol));
  // A's surface point (1,0,0) and B's (0.5,0,0).
  EXPECT_TRUE(vecNear(c.point, Vec3(0.75, 0, 0), kTol));
}

TEST(CollideSphereSphere, UnequalRadiiMidpointAndDiagonalNormal) {
  ContactPoint c;
  const Vec3 ca(1, 2, 3), cb = ca + Vec3(3, 0, 4) * (1.0 / 5.0) * 2.0;  // 2 apart
  ASSERT_EQ(collideSphereSphere(ca, 0.5, cb, 1.7, 0.0, &c), 1);
  EXPECT_NEAR(c.depth, 0.2, kTol);
  const Vec3 n = Vec3(-3, 0, -4) / 5.0;
  EXPECT_TRUE(vecNear(c.normal, n, kTol));
  EXPECT_TRUE(vecNear(c.point, 0.5 * ((ca - 0.5 * n) + (cb + 1.7 * n)), kTol));
}

TEST(CollideSphereSphere, SeparationWithinMarginIsNegativeDepthBeyondIsNone) {
  ContactPoint c;
  ASSERT_EQ(collideSphereSphere(Vec3(0, 0, 0), 1.0, Vec3(0, 2.05, 0), 1.0, 0.1, &c), 1);
  EXPECT_NEAR(c.depth, -0.05, kTol);
  EXPECT_TRUE(vecNear(c.normal, Vec3(0, -1, 0), kTol));
  EXPECT_EQ(collideSphereSphere(Vec3(0, 0, 0), 1.0, Vec3(0, 2.05, 0), 1.0, 0.04, &c), 0);
}

TEST(CollideSphereSphere, ConcentricSpheresGetAUnitNormalAndFullDepth) {
  ContactPoint c;
  ASSERT_EQ(collideSphereSphere(Vec3(1, 1, 1), 0.3, Vec3(1, 1, 1), 0.2, 0.0, &c), 1);
  EXPECT_NEAR(c.depth, 0.5, kTol);
  EXPECT_NEAR(c.normal.norm(), 1.0, kTol);
  EXPECT_TRUE(c.point.allFinite());
}

// ----------------------------------------------------------------- sphere-plane

TEST(CollideSpherePlane, RestingOnHorizontalPlane) {
  PlaneGeom ground{Vec3::UnitZ(), 1.0};
  ContactPoint c;
  ASSERT_EQ(collideSpherePlane(Vec3(2, 3, 1.8), 1.0, ground, 0.0, &c), 1);
  EXPECT_NEAR(c.depth, 0.2, kTol);
  EXPECT_TRUE(vecNear(c.normal, Vec3::UnitZ(), kTol));
  // Sphere bottom at z = 0.8, plane at z = 1.
  EXPECT_TRUE(vecNear(c.point, Vec3(2, 3, 0.9), kTol));
}

TEST(CollideSpherePlane, TiltedPlane) {
  const Vec3 n = Vec3(1, -2, 2) / 3.0;
  const double offset = 0.5;
  const Vec3 on_plane = offset * n + Vec3(2, 1, 0);  // (2,1,0) is orthogonal to n
  const Vec3 centre = on_plane + 0.7 * n;
  ContactPoint c;
  ASSERT_EQ(collideSpherePlane(centre, 0.75, PlaneGeom{n, offset}, 0.0, &c), 1);
  EXPECT_NEAR(c.depth, 0.05, kTol);
  EXPECT_TRUE(vecNear(c.normal, n, kTol));
  EXPECT_TRUE(vecNear(c.point, on_plane - 0.025 * n, kTol));
}

TEST(CollideSpherePlane, NonUnitNormalIsNormalised) {
  ContactPoint c;
  ASSERT_EQ(collideSpherePlane(Vec3(0, 0, 0.9), 1.0, PlaneGeom{Vec3(0, 0, 2), 0.0}, 0.0, &c), 1);
  EXPECT_NEAR(c.depth, 0.1, kTol);
  EXPECT_TRUE(vecNear(c.normal, Vec3::UnitZ(), kTol));
}

TEST(CollideSpherePlane, MarginBoundaryAndBelowPlane) {
  const PlaneGeom ground{Vec3::UnitZ(), 0.0};
  ContactPoint c;
  ASSERT_EQ(collideSpherePlane(Vec3(0, 0, 1.03), 1.0, ground, 0.05, &c), 1);
  EXPECT_NEAR(c.depth, -0.03, kTol);
  EXPECT_EQ(collideSpherePlane(Vec3(0, 0, 1.03), 1.0, ground, 0.02, &c), 0);
  // The plane bounds a solid half-space: a sphere fully beneath it still
  // collides, pushed up.
  ASSERT_EQ(collideSpherePlane(Vec3(0, 0, -3.0), 1.0, ground, 0.0, &c), 1);
  EXPECT_NEAR(c.depth, 4.0, kTol);
  EXPECT_TRUE(vecNear(c.normal, Vec3::UnitZ(), kTol));
}

// ------------------------------------------------------------------- sphere-box

class CollideSphereBoxTest : public ::testing::Test {
 protected:
  // Runs the query with the sphere given in box-local coordinates and checks
  // the world-space result against the local-frame expectation.
  void expectContact(const Vec3& centre_local, double r, double margin, const Vec3& normal_local,
                     double depth, const Vec3& point_local) {
    ContactPoint c;
    ASSERT_EQ(collideSphereBox(box.apply(centre_local), r, box, half, margin, &c), 1);
    EXPECT_NEAR(c.depth, depth, 1e-12);
    EXPECT_TRUE(vecNear(c.normal, box.rot * normal_local, 1e-12));
    EXPECT_TRUE(vecNear(c.point, box.apply(point_local), 1e-12));
  }
  Pose box = skewedPose();
  Vec3 half = Vec3(1, 2, 3);
};

TEST_F(CollideSphereBoxTest, Face) {
  expectContact(Vec3(1.3, 0.1, -0.2), 0.5, 0.0, Vec3(1, 0, 0), 0.2, Vec3(0.9, 0.1, -0.2));
}

TEST_F(CollideSphereBoxTest, Edge) {
  // Closest point (1, 2, 0.5), offset (0.3, 0.4, 0).
  expectContact(Vec3(1.3, 2.4, 0.5), 0.6, 0.0, Vec3(0.6, 0.8, 0), 0.1, Vec3(0.97, 1.96, 0.5));
}

TEST_F(CollideSphereBoxTest, Corner) {
  // Offset (0.2, 0.2, 0.1) from corner (1, 2, 3): distance 0.3.
  const Vec3 n = Vec3(2, 2, 1) / 3.0;
  const Vec3 corner(1, 2, 3);
  expectContact(corner + Vec3(0.2, 0.2, 0.1), 0.35, 0.0, n, 0.05, corner - 0.025 * n);
}

TEST_F(CollideSphereBoxTest, CentreInsidePushesOutThroughNearestFace) {
  // Rooms to the faces: x 0.1, y 1.5, z 2.0.
  expectContact(Vec3(0.9, 0.5, 1.0), 0.2, 0.0, Vec3(1, 0, 0), 0.3, Vec3(0.85, 0.5, 1.0));
  // Nearest face on the negative side of y.
  expectContact(Vec3(0.2, -1.95, 0.3), 0.2, 0.0, Vec3(0, -1, 0), 0.25, Vec3(0.2, -1.875, 0.3));
}

TEST_F(CollideSphereBoxTest, CentreAtBoxCentreUsesThinnestDirection) {
  expectContact(Vec3(0, 0, 0), 0.5, 0.0, Vec3(1, 0, 0), 1.5, Vec3(0.25, 0, 0));
}

TEST_F(CollideSphereBoxTest, MarginAndMiss) {
  expectContact(Vec3(1.05, 0, 0), 0.04, 0.02, Vec3(1, 0, 0), -0.01, Vec3(1.005, 0, 0));
  ContactPoint c;
  EXPECT_EQ(collideSphereBox(box.apply(Vec3(1.05, 0, 0)), 0.04, box, half, 0.005, &c), 0);
  // Near the corner the face distances (0.2 each) are within reach but the
  // true distance (0.2*sqrt(3) = 0.346) is not.
  EXPECT_EQ(collideSphereBox(box.apply(Vec3(1.2, 2.2, 3.2)), 0.3, box, half, 0.01, &c), 0);
}

// -------------------------------------------------------------- sphere-cylinder

class CollideSphereCylinderTest : public ::testing::Test {
 protected:
  void expectContact(const Vec3& centre_local, double r, double margin, const Vec3& normal_local,
                     double depth, const Vec3& point_local) {
    ContactPoint c;
    ASSERT_EQ(collideSphereCylinder(cyl.apply(centre_local), r, cyl, radius, half_height, margin,
                                    &c),
              1);
    EXPECT_NEAR(c.depth, depth, 1e-12);
    EXPECT_TRUE(vecNear(c.normal, cyl.rot * normal_local, 1e-12));
    EXPECT_TRUE(vecNear(c.point, cyl.apply(point_local), 1e-12));
  }
  int count(const Vec3& centre_local, double r, double margin) {
    ContactPoint c;
    return collideSphereCylinder(cyl.apply(centre_local), r, cyl, radius, half_height, margin,
                                 &c);
  }
  Pose cyl = skewedPose();
  double radius = 0.5;
  double half_height = 1.0;
};

TEST_F(CollideSphereCylinderTest, Side) {
  const Vec3 radial(std::cos(kPi / 6), std::sin(kPi / 6), 0.0);
  expectContact(0.7 * radial + Vec3(0, 0, 0.3), 0.3, 0.0, radial, 0.1,
                0.45 * radial + Vec3(0, 0, 0.3));
}

TEST_F(CollideSphereCylinderTest, BottomCapFace) {
  expectContact(Vec3(0.2, 0.1, -1.25), 0.3, 0.0, Vec3(0, 0, -1), 0.05, Vec3(0.2, 0.1, -0.975));
}

TEST_F(CollideSphereCylinderTest, RimEdge) {
  // Offset (0.3, 0, 0.4) from the rim point (0.5, 0, 1), turned by 40 deg.
  const Quat turn = rotZ(40.0 * kPi / 180.0);
  const Vec3 rim = turn * Vec3(0.5, 0, 1);
  const Vec3 n = turn * Vec3(0.6, 0, 0.8);
  expectContact(rim + 0.5 * n, 0.6, 0.0, n, 0.1, rim - 0.05 * n);
}

TEST_F(CollideSphereCylinderTest, RimRegionMissesWhenOnlyAxisDistancesAreWithinReach) {
  // Radial and axial gaps are 0.3 each, the true distance to the rim 0.424.
  EXPECT_EQ(count(Vec3(0.8, 0, 1.3), 0.35, 0.05), 0);
  EXPECT_EQ(count(Vec3(0.8, 0, 1.3), 0.45, 0.0), 1);
}

TEST_F(CollideSphereCylinderTest, CentreInsideNearMantle) {
  const Quat turn = rotZ(-1.1);
  const Vec3 radial = turn * Vec3::UnitX();
  // Room to the mantle 0.05, to the top cap 0.8.
  expectContact(0.45 * radial + Vec3(0, 0, 0.2), 0.1, 0.0, radial, 0.15,
                0.425 * radial + Vec3(0, 0, 0.2));
}

TEST_F(CollideSphereCylinderTest, CentreInsideNearCap) {
  // Room to the top cap 0.1, to the mantle 0.5 - 0.141 = 0.359.
  expectContact(Vec3(0.1, 0.1, 0.9), 0.2, 0.0, Vec3(0, 0, 1), 0.3, Vec3(0.1, 0.1, 0.85));
}

TEST_F(CollideSphereCylinderTest, CentreOnAxisOfLongCylinderExitsSideways) {
  ContactPoint c;
  ASSERT_EQ(collideSphereCylinder(cyl.pos, 0.2, cyl, radius, half_height, 0.0, &c), 1);
  EXPECT_NEAR(c.depth, 0.7, kTol);
  EXPECT_NEAR(c.normal.norm(), 1.0, kTol);
  EXPECT_NEAR(c.normal.dot(cyl.rot * Vec3::UnitZ()), 0.0, kTol);
}

TEST_F(CollideSphereCylinderTest, CentreAtCentreOfFlatDiscExitsThroughCap) {
  radius = 2.0;
  half_height = 0.25;
  expectContact(Vec3(0, 0, 0), 0.1, 0.0, Vec3(0, 0, 1), 0.35, Vec3(0, 0, 0.075));
}

TEST_F(CollideSphereCylinderTest, CentreOnMantleWithinRoundingIsAMantleContact) {
  // Centres on the mantle, half of them nudged an ulp or two outside: the
  // contact must be the mantle's, with a finite normal, whichever side of
  // the clamp rounding puts them.
  const Pose upright;  // exact local coordinates
  int outside = 0;
  for (int k = 0; k < 2000; ++k) {
    const double angle = 0.001 + k * (2.0 * kPi / 2000.0);
    const Vec3 radial(std::cos(angle), std::sin(angle), 0.0);
    Vec3 centre = 0.5 * radial + Vec3(0, 0, 0.2);
    if (k % 2) {
      for (int nudge = 0; nudge < 8 && std::hypot(centre.x(), centre.y()) <= 0.5; ++nudge)
        centre.x() = std::nextafter(centre.x(), centre.x() > 0 ? 1.0 : -1.0);
      if (std::hypot(centre.x(), centre.y()) > 0.5) ++outside;
    }
    ContactPoint c;
    ASSERT_EQ(collideSphereCylinder(centre, 0.1, upright, 0.5, 1.0, 0.0, &c), 1) << k;
    ASSERT_TRUE(c.normal.allFinite()) << k;
    EXPECT_NEAR(c.depth, 0.1, 1e-12) << k;
    EXPECT_TRUE(vecNear(c.normal, radial, 1e-9)) << k;
  }
  EXPECT_GT(outside, 500);
}

TEST_F(CollideSphereCylinderTest, MarginAndMiss) {
  expectContact(Vec3(0, 0, 1.42), 0.4, 0.05, Vec3(0, 0, 1), -0.02, Vec3(0, 0, 1.01));
  EXPECT_EQ(count(Vec3(0, 0, 1.42), 0.4, 0.01), 0);
  EXPECT_EQ(count(Vec3(0.95, 0, 0), 0.4, 0.01), 0);
}

// --------------------------------------------------------------- cylinder-plane

Pose cylinderPose(const Quat& rot, const Vec3& pos) {
  Pose pose;
  pose.rot = rot;
  pose.pos = pos;
  return pose;
}

TEST(CollideCylinderPlane, LyingWheelTouchesAtBothEndsOfLowestGeneratrix) {
  // Axis along world x (local z turned by 90 deg about y), radius 0.5, sunk 0.01.
  const Pose wheel = cylinderPose(Quat(Eigen::AngleAxisd(kPi / 2, Vec3::UnitY())),
                                  Vec3(0.3, -0.2, 0.49));
  ContactPoint c[4];
  const int n = collideCylinderPlane(wheel, 0.5, 1.0, PlaneGeom{Vec3::UnitZ(), 0.0}, 0.005, c);
  ASSERT_EQ(n, 2);
  double xs[2];
  for (int i = 0; i < n; ++i) {
    EXPECT_NEAR(c[i].depth, 0.01, 1e-12);
    EXPECT_TRUE(vecNear(c[i].normal, Vec3::UnitZ(), 1e-12));
    EXPECT_NEAR(c[i].point.y(), -0.2, 1e-12);
    EXPECT_NEAR(c[i].point.z(), -0.005, 1e-12);
    xs[i] = c[i].point.x();
  }
  EXPECT_NEAR(std::min(xs[0], xs[1]), -0.7, 1e-12);
  EXPECT_NEAR(std::max(xs[0], xs[1]), 1.3, 1e-12);
}

TEST(CollideCylinderPlane, LyingWheelOnTiltedGround) {
  // Ground tilted about x, wheel axis along x lying on it.
  const double slope = 0.3;
  const Vec3 n(0.0, -std::sin(slope), std::cos(slope));
  const Quat lay = Quat(Eigen::AngleAxisd(slope, Vec3::UnitX())) *
                   Quat(Eigen::AngleAxisd(kPi / 2, Vec3::UnitY()));
  const Pose wheel = cylinderPose(lay, Vec3(2.0, 0.0, 0.0) + (0.4 - 0.02) * n);
  ContactPoint c[4];
  ASSERT_EQ(collideCylinderPlane(wheel, 0.4, 0.6, PlaneGeom{n, 0.0}, 0.01, c), 2);
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(c[i].depth, 0.02, 1e-12);
    EXPECT_TRUE(vecNear(c[i].normal, n, 1e-12));
  }
  EXPECT_NEAR((c[0].point - c[1].point).norm(), 1.2, 1e-12);
}

TEST(CollideCylinderPlane, StandingCylinderSpreadsFourPointsOnBottomRim) {
  for (const Quat& rot : {rotZ(0.3), Quat(Eigen::AngleAxisd(kPi, Vec3::UnitX()))}) {
    const Pose drum = cylinderPose(rot, Vec3(1, 2, 0.99));
    ContactPoint c[4];
    const int n = collideCylinderPlane(drum, 0.5, 1.0, PlaneGeom{Vec3::UnitZ(), 0.0}, 0.005, c);
    ASSERT_EQ(n, 4);
    Vec3 centroid = Vec3::Zero();
    for (int i = 0; i < n; ++i) {
      EXPECT_NEAR(c[i].depth, 0.01, 1e-12);
      EXPECT_NEAR(c[i].point.z(), -0.005, 1e-12);
      EXPECT_NEAR((c[i].point - Vec3(1, 2, -0.005)).norm(), 0.5, 1e-12);
      centroid += c[i].point / n;
      // The spread is anchored on the body's x axis, so the points turn with
      // the drum instead of sitting still while it spins.
      const Vec3 body_x = rot * Vec3::UnitX();
      const Vec3 from_axis = (c[i].point - Vec3(1, 2, -0.005)) / 0.5;
      EXPECT_NEAR(std::abs(from_axis.dot(body_x)) + std::abs(from_axis.dot(rot * Vec3::UnitY())),
                  1.0, 1e-9);
      for (int j = 0; j < i; ++j)
        EXPECT_GE((c[i].point - c[j].point).norm(), 0.5 * std::sqrt(2.0) - 1e-9);
    }
    // Support polygon centred under the axis.
    EXPECT_TRUE(vecNear(centroid, Vec3(1, 2, -0.005), 1e-12));
  }
}

TEST(CollideCylinderPlane, TiltedCylinderTouchesAtLowestRimPoint) {
  const double s = std::sqrt(0.5);
  const Pose can = cylinderPose(Quat(Eigen::AngleAxisd(kPi / 4, Vec3::UnitY())),
                                Vec3(0, 0, (1.0 + 0.5) * s - 0.02));
  ContactPoint c[4];
  ASSERT_EQ(collideCylinderPlane(can, 0.5, 1.0, PlaneGeom{Vec3::UnitZ(), 0.0}, 0.01, c), 1);
  EXPECT_NEAR(c[0].depth, 0.02, 1e-12);
  // Lowest rim point: bottom cap centre (-s, 0, .) shifted by +0.5*s in x.
  EXPECT_TRUE(vecNear(c[0].point, Vec3(-1.0 * s + 0.5 * s, 0, -0.01), 1e-12));
}

TEST(CollideCylinderPlane, NearlyLyingCylinderReportsBothGeneratrixEndsDeepestFirst) {
  const double tilt = 0.01;  // axis dips 2*sin(tilt) = 0.02 over its length
  const Quat rot = Quat(Eigen::AngleAxisd(-tilt, Vec3::UnitY())) *
                   Quat(Eigen::AngleAxisd(kPi / 2, Vec3::UnitY()));
  const double low_end = -std::sin(tilt) - 0.5 * std::cos(tilt);  // relative to centre
  const Pose roller = cylinderPose(rot, Vec3(0, 0, -low_end - 0.015));
  ContactPoint c[4];
  ASSERT_EQ(collideCylinderPlane(roller, 0.5, 1.0, PlaneGeom{Vec3::UnitZ(), 0.0}, 0.01, c), 2);
  EXPECT_NEAR(c[0].depth, 0.015, 1e-12);
  EXPECT_NEAR(c[1].depth, 0.015 - 2.0 * std::sin(tilt), 1e-12);
}

TEST(CollideCylinderPlane, SubmergedCylinderCapsAtFourDeepest) {
  const Pose drum = cylinderPose(Quat::Identity(), Vec3(0, 0, -5));
  ContactPoint c[4];
  ASSERT_EQ(collideCylinderPlane(drum, 0.5, 1.0, PlaneGeom{Vec3::UnitZ(), 0.0}, 0.0, c), 4);
  for (const ContactPoint& p : c) EXPECT_NEAR(p.depth, 6.0, 1e-12);
}

TEST(CollideCylinderPlane, NothingBeyondMargin) {
  const Pose drum = cylinderPose(Quat::Identity(), Vec3(0, 0, 1.02));
  ContactPoint c[4];
  EXPECT_EQ(collideCylinderPlane(drum, 0.5, 1.0, PlaneGeom{Vec3::UnitZ(), 0.0}, 0.01, c), 0);
  EXPECT_EQ(collideCylinderPlane(drum, 0.5, 1.0, PlaneGeom{Vec3::UnitZ(), 0.0}, 0.03, c), 4);
}

// -------------------------------------------------------------------- box-plane

TEST(CollideBoxPlane, FlatBoxGivesFourBottomCorners) {
  Pose crate;
  crate.pos = Vec3(3, 4, 0.24);
  crate.rot = rotZ(0.4);
  ContactPoint c[8];
  const int n = collideBoxPlane(crate, Vec3(1, 0.5, 0.25), PlaneGeom{Vec3::UnitZ(), 0.0}, 0.0, c);
  ASSERT_EQ(n, 4);
  for (int i = 0; i < n; ++i) {
    EXPECT_NEAR(c[i].depth, 0.01, 1e-12);
    EXPECT_NEAR(c[i].point.z(), -0.005, 1e-12);
    EXPECT_NEAR((c[i].point.head<2>() - Eigen::Vector2d(3, 4)).norm(), std::sqrt(1.25), 1e-12);
  }
}

TEST(CollideBoxPlane, TiltedBoxVertexDepths) {
  // Tilted by theta about x: a corner (x, y, z) sits at y sin + z cos above
  // the centre, so the lowest edge is y = -0.5, z = -0.25.
  const double theta = 0.3;
  const Vec3 half(1, 0.5, 0.25);
  const double lowest = -0.5 * std::sin(theta) - 0.25 * std::cos(theta);
  const double second = 0.5 * std::sin(theta) - 0.25 * std::cos(theta);
  Pose crate;
  crate.rot = Quat(Eigen::AngleAxisd(theta, Vec3::UnitX()));
  crate.pos = Vec3(0, 0, -lowest - 0.02);
  const PlaneGeom ground{Vec3::UnitZ(), 0.0};

  ContactPoint c[8];
  ASSERT_EQ(collideBoxPlane(crate, half, ground, 0.01, c), 2);
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(c[i].depth, 0.02, 1e-12);
    EXPECT_NEAR(std::abs(c[i].point.x()), 1.0, 1e-12);
    EXPECT_NEAR(c[i].point.z(), -0.01, 1e-12);
  }
  EXPECT_NE(c[0].point.x(), c[1].point.x());

  // A margin reaching the next edge adds its two corners with their
  // (negative) depth.
  const int n = collideBoxPlane(crate, half, ground, 0.3, c);
  ASSERT_EQ(n, 4);
  int deep = 0, shallow = 0;
  for (int i = 0; i < n; ++i) {
    if (std::abs(c[i].depth - 0.02) < 1e-12) ++deep;
    if (std::abs(c[i].depth - (0.02 - (second - lowest))) < 1e-12) ++shallow;
  }
  EXPECT_EQ(deep, 2);
  EXPECT_EQ(shallow, 2);
}

TEST(CollideBoxPlane, CornerDownOnTiltedPlane) {
  // Box standing on one corner: its body diagonal along the plane normal.
  const Vec3 n = Vec3(0.2, -0.3, 1.0).normalized();
  const Vec3 half(0.5, 0.5, 0.5);
  Pose crate;
  // (Quat::FromTwoVectors would do, but its SVD fallback trips a spurious
  // -Wmaybe-uninitialized inside Eigen with GCC 12.)
  const Vec3 from = Vec3(-1, -1, -1).normalized();
  const Vec3 to = -n;
  crate.rot = Quat(Eigen::AngleAxisd(std::acos(from.dot(to)), from.cross(to).normalized()));
  const double diag = half.norm();
  crate.pos = Vec3(1, 1, 0) + (diag - 0.03) * n;
  const double offset = n.dot(Vec3(1, 1, 0));
  ContactPoint c[8];
  ASSERT_EQ(collideBoxPlane(crate, half, PlaneGeom{n, offset}, 0.01, c), 1);
  EXPECT_NEAR(c[0].depth, 0.03, 1e-12);
  EXPECT_TRUE(vecNear(c[0].normal, n, 1e-12));
  EXPECT_TRUE(vecNear(c[0].point, Vec3(1, 1, 0) - 0.015 * n, 1e-12));
}

}  // namespace
}  // namespace berm_sim
