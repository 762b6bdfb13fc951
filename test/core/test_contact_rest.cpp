// Verification 2: sphere at rest on a plane.
#include <gtest/gtest.h>

#include <cstdio>

#include "world_fixtures.h"

namespace berm_sim {

TEST(ContactRest, ForceEqualsWeightPenetrationMatchesHertzNoDrift) {
  ContactMaterial m;
  m.elasticity = 1e10;
  m.poisson = 0.25;
  m.restitution = 0.3;
  m.friction = 0.5;
  m.rolling = 0.2;
  World w = test::groundWorld(m);
  const double r = 0.1, rho = 2600.0;
  const double mass = test::sphereMass(r, rho);
  w.particles().add(Vec3(0, 0, r), r, rho, w.materials().id("rock"));
  for (int i = 0; i < 500; ++i) w.step();
  ASSERT_EQ(w.sphereContacts().size(), 1u);
  const double force = w.sphereContacts()[0].lambda[0] / w.settings().h;
  EXPECT_NEAR(force / (mass * 9.81), 1.0, 1e-6);

  // Hertz overlap for a sphere on a flat (effective diameter 2r):
  // delta = (m g / k_n)^(2/3), k_n = E sqrt(2 d) / (3 (1 - nu^2)).
  const double kn = hertzCoefficient(m, 2.0 * r);
  const double delta = std::pow(mass * 9.81 / kn, 2.0 / 3.0);
  const double overlap = r - w.particles().x[0].z();
  EXPECT_NEAR(overlap / delta, 1.0, 0.05) << "overlap " << overlap << " m, Hertz " << delta << " m";

  const Vec3 x_settled = w.particles().x[0];
  for (int i = 0; i < 10000; ++i) {
    w.step();
    ASSERT_EQ(w.sphereContacts().size(), 1u) << "contact lost at step " << i;
  }
  EXPECT_LT((w.particles().x[0] - x_settled).norm(), 1e-9);
  EXPECT_LT(w.particles().v[0].norm(), 1e-9);
  std::printf("rest: force / (m g) = %.9f, overlap / Hertz = %.4f, drift over 10000 steps %.3e m\n",
              force / (mass * 9.81), overlap / delta, (w.particles().x[0] - x_settled).norm());
}

}  // namespace berm_sim

namespace berm_sim {

// Changing h mid-run (model.md section 8: SPOOK's coefficients depend on h)
// must not disturb resting contacts: a, Upsilon and Sigma cached from the
// old step would leave a resting column of ten spheres out of balance.
// (Warm-start impulses are also rescaled to the new h; with 50 sweeps the
// solve converges without that, so this test checks the coefficients.)
TEST(ContactRest, ChangingTheTimeStepKeepsAStackAtRest) {
  ContactMaterial m;
  World w = test::groundWorld(m, m);
  w.settings().iterations = 50;
  const double r = 0.1, rho = 2600.0;
  for (int k = 0; k < 10; ++k) w.particles().add(Vec3(0, 0, r + 2 * r * k), r, rho, w.materials().id("rock"));
  for (int i = 0; i < 3000; ++i) w.step();
  const Vec3 top = w.particles().x[9];
  w.settings().h = 5e-3;
  double worst_speed = 0.0;
  for (int i = 0; i < 200; ++i) {
    w.step();
    for (const Vec3& v : w.particles().v) worst_speed = std::max(worst_speed, v.norm());
  }
  EXPECT_LT(worst_speed, 1e-4) << "the stack moved after the change of h";
  EXPECT_LT((w.particles().x[9] - top).norm(), 1e-6);
  std::printf("h change 1e-3 -> 5e-3: largest speed afterwards %.2e m/s, top displacement %.2e m\n", worst_speed,
              (w.particles().x[9] - top).norm());
}

}  // namespace berm_sim
