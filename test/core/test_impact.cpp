// Verifications 5-7: normal restitution, oblique impact, Newton's cradle.
#include <gtest/gtest.h>

#include <cstdio>

#include "world_fixtures.h"

namespace berm_sim {

namespace {

/// Drops a sphere onto the plane at speed v_in; returns v_out / v_in from the
/// normal velocity just before and just after the bounce (the one step of
/// gravity in between is removed).
double planeRestitution(double e, double v_in) {
  ContactMaterial m;
  m.restitution = e;
  m.friction = 0.5;
  World w = test::groundWorld(m, {}, 1e-4);
  const double r = 0.1;
  w.particles().add(Vec3(0, 0, r + 0.002), r, 2600.0, w.materials().id("rock"), Vec3(0, 0, -v_in));
  for (int i = 0; i < 20000; ++i) {
    const double before = w.particles().v[0].z();
    w.step();
    const double after = w.particles().v[0].z();
    if (after > 0.0) return (after + 9.81 * w.settings().h) / -before;
  }
  return -1.0;
}

}  // namespace

TEST(Impact, NormalRestitutionOnPlane) {
  for (double e : {0.3, 0.75}) {
    const double measured = planeRestitution(e, 3.0);
    EXPECT_NEAR(measured / e, 1.0, 0.05) << "e = " << e;
    std::printf("restitution on plane: e = %.2f measured %.4f\n", e, measured);
  }
}

TEST(Impact, NormalRestitutionBetweenSpheres) {
  for (double e : {0.3, 0.75}) {
    ContactMaterial pp;
    pp.restitution = e;
    World::Settings s;
    s.h = 1e-4;
    s.gravity = Vec3::Zero();
    World w(s);
    const auto rock = w.materials().addMaterial("rock");
    w.materials().setPair(rock, rock, pp);
    const double r = 0.1, v = 2.0;
    w.particles().add(Vec3(0, 0, 0), r, 2600.0, rock, Vec3(v, 0, 0));
    w.particles().add(Vec3(2 * r + 0.001, 0, 0), r, 2600.0, rock);
    for (int i = 0; i < 200; ++i) w.step();
    const double sep = w.particles().v[1].x() - w.particles().v[0].x();
    EXPECT_NEAR(sep / (e * v), 1.0, 0.05) << "e = " << e;
    std::printf("restitution sphere-sphere: e = %.2f measured %.4f\n", e, sep / v);
    // Momentum is conserved exactly by equal and opposite impulses.
    EXPECT_NEAR(w.particles().v[0].x() + w.particles().v[1].x(), v, 1e-9);
  }
}

// Chung & Ooi (2011), benchmark test 4: oblique impact of an aluminium-oxide
// sphere (r = 2.5 mm, 4000 kg/m^3, E = 3.8e11 Pa, nu = 0.23) on a plane at
// 3.9 m/s, mu = 0.092, e = 0.98. Rigid-body theory with Coulomb friction:
// the contact point sticks (v_t' = 5/7 v_t, omega' r = v_t') while
// tan(theta) <= 7/2 mu (1 + e), i.e. theta <= 32.5 deg from the normal, and
// slides beyond (v_t' = v_t - mu (1 + e) v_n, omega' r = 5/2 mu (1 + e) v_n).
TEST(Impact, ObliqueImpactMatchesRigidBodyTheory) {
  const double r = 0.0025, rho = 4000.0, speed = 3.9, mu = 0.092, e = 0.98;
  ContactMaterial m;
  m.elasticity = 3.8e11;
  m.poisson = 0.23;
  m.restitution = e;
  m.friction = mu;
  for (double deg : {5.0, 15.0, 25.0, 30.0, 35.0, 45.0, 60.0, 75.0, 85.0}) {
    World w = test::groundWorld(m, {}, 1e-6);
    w.settings().gravity = Vec3::Zero();
    const double th = deg * M_PI / 180.0;
    const double vn = speed * std::cos(th), vt = speed * std::sin(th);
    w.particles().add(Vec3(0, 0, r + 1e-6), r, rho, w.materials().id("rock"), Vec3(vt, 0, -vn));
    for (int i = 0; i < 400; ++i) w.step();
    ASSERT_GT(w.particles().v[0].z(), 0.0) << deg << " deg: no rebound";
    double vt_exp, spin_exp;
    if (std::tan(th) <= 3.5 * mu * (1 + e)) {
      vt_exp = 5.0 / 7.0 * vt;
      spin_exp = vt_exp;
    } else {
      vt_exp = vt - mu * (1 + e) * vn;
      spin_exp = 2.5 * mu * (1 + e) * vn;
    }
    // Rolling along +x turns about +y: v_contact = v_x - omega_y r.
    const double spin = w.particles().w[0].y() * r;
    EXPECT_NEAR(w.particles().v[0].x(), vt_exp, 0.02 * vt) << deg << " deg: tangential rebound";
    EXPECT_NEAR(spin, spin_exp, 0.02 * vt) << deg << " deg: spin";
    EXPECT_NEAR(w.particles().v[0].z() / vn, e, 0.02) << deg << " deg: normal rebound";
    std::printf("oblique %4.1f deg: v_t' %.4f (theory %.4f) m/s, omega r %.4f (theory %.4f) m/s\n", deg,
                w.particles().v[0].x(), vt_exp, spin, spin_exp);
  }
}

// Newton's cradle: five touching spheres, the first arriving at v. A
// non-smooth impact law moves the impulse through the whole chain in one
// step: after a single step the last ball carries v and the others rest
// (a smooth DEM needs many steps for the wave to cross the chain).
TEST(Impact, NewtonsCradleInOneStep) {
  World::Settings s;
  s.h = 1e-3;
  s.gravity = Vec3::Zero();
  World w(s);
  const auto steel = w.materials().addMaterial("steel");
  ContactMaterial m;
  m.restitution = 1.0;
  m.friction = 0.0;
  w.materials().setPair(steel, steel, m);
  const double r = 0.05, v = 1.0;
  for (int i = 0; i < 5; ++i) {
    w.particles().add(Vec3(2 * r * i, 0, 0), r, 7800.0, steel, i == 0 ? Vec3(v, 0, 0) : Vec3::Zero());
  }
  w.step();
  const auto& pv = w.particles().v;
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(pv[i].x(), 0.0, 1e-6) << "ball " << i;
  EXPECT_NEAR(pv[4].x(), v, 1e-6);
  EXPECT_GE(w.stats().impact_substages, 4);
  std::printf("cradle after one step: v1..v5 = %.2e %.2e %.2e %.2e %.6f m/s\n", pv[0].x(), pv[1].x(), pv[2].x(),
              pv[3].x(), pv[4].x());
}

}  // namespace berm_sim
