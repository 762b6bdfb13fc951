// Particle sleeping (World::Settings::sleep_speed; Servin & Wang 2016's
// adaptive model reduction in its simplest form): a settled pile freezes,
// holds exactly still and costs no contacts; woken, its contacts start from
// the kept impulses (warm) and it stays where it was; moving particles and
// particles inside a wake region never sleep.
#include <gtest/gtest.h>

#include <cmath>

#include "berm_sim/core/pile_scene.h"
#include "world_fixtures.h"

namespace berm_sim {
namespace {

double maxSpeed(const World& w) {
  double v = 0.0;
  for (const Vec3& x : w.particles().v) v = std::max(v, x.norm());
  return v;
}

/// The largest rim speed |w| r [m/s].
double maxRimSpeed(const World& w) {
  const Particles& p = w.particles();
  double v = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) v = std::max(v, p.w[i].norm() * p.radius[i]);
  return v;
}

World settledPile(std::size_t count) {
  World::Settings s;
  s.h = 1e-3;
  s.iterations = 50;
  s.tolerance = 1e-4;
  World w(s);
  PileSpec spec;
  spec.count = count;
  spec.d_min = 0.1;
  spec.d_max = 0.3;
  spec.box_side = 1.2;
  spec.seed = 3;
  buildPile(w, spec);
  for (int k = 0; k < 10000; ++k) {
    w.step();
    if (k > 500 && maxSpeed(w) < 0.01 && maxRimSpeed(w) < 0.01) break;
  }
  return w;
}

TEST(Sleep, ASettledPileSleepsHoldsStillAndWakesWarm) {
  World w = settledPile(300);
  const std::size_t n = w.particles().size();
  ASSERT_LT(maxSpeed(w), 0.01) << "the pile did not settle";
  ASSERT_LT(maxRimSpeed(w), 0.01) << "the pile did not settle (a particle still rolls)";
  const std::size_t awake_contacts = w.sphereContacts().size();
  ASSERT_GT(awake_contacts, n);  // a pile: more contacts than particles

  w.settings().sleep_speed = 0.02;
  w.settings().sleep_steps = 20;
  for (int k = 0; k < 25; ++k) w.step();
  EXPECT_EQ(w.stats().sleeping, n);
  // Asleep, nothing is solved: no particle-particle or particle-wall contact.
  EXPECT_EQ(w.sphereContacts().size(), 0u);
  const std::vector<Vec3> frozen = w.particles().x;
  for (int k = 0; k < 100; ++k) w.step();
  EXPECT_EQ(w.particles().x, frozen);  // exactly still
  EXPECT_EQ(w.kineticEnergy(), 0.0);

  // A wake region over the whole box wakes every particle at once, and the
  // contacts are warm-started from the impulses kept while asleep.
  Aabb all;
  all.lo = Vec3(-10, -10, -10);
  all.hi = Vec3(10, 10, 10);
  w.setWakeRegions({all});
  w.step();
  EXPECT_EQ(w.stats().sleeping, 0u);
  EXPECT_NEAR(double(w.sphereContacts().size()), double(awake_contacts), 0.02 * awake_contacts);
  EXPECT_GT(w.stats().warm_started, 0.95 * w.sphereContacts().size());
  // Woken warm, the pile does not sag or jump: every particle within 1 mm of
  // where it slept after 0.3 s, and slow.
  for (int k = 0; k < 300; ++k) w.step();
  double moved = 0.0;
  for (std::size_t i = 0; i < n; ++i) moved = std::max(moved, (w.particles().x[i] - frozen[i]).norm());
  EXPECT_LT(moved, 1e-3);
  EXPECT_LT(maxSpeed(w), 0.02);
}

TEST(Sleep, MovingParticlesAndParticlesInAWakeRegionStayAwake) {
  ContactMaterial rg;
  rg.friction = 0.5;
  rg.restitution = 0.0;
  World w = test::groundWorld(rg);
  w.settings().sleep_speed = 0.02;
  w.settings().sleep_steps = 20;
  const std::uint16_t rock = w.materials().id("rock");
  const std::uint32_t falling = w.particles().add(Vec3(0, 0, 2.0), 0.2, 2600.0, rock);
  const std::uint32_t resting = w.particles().add(Vec3(5, 0, 0.2), 0.2, 2600.0, rock);
  Aabb around_resting;
  around_resting.lo = Vec3(4, -1, -1);
  around_resting.hi = Vec3(6, 1, 1);
  w.setWakeRegions({around_resting});
  // Free fall from 1.8 m takes 0.6 s: awake all the way down.
  bool slept_in_flight = false;
  while (w.particles().x[falling].z() > 0.25) {
    w.step();
    slept_in_flight = slept_in_flight || w.particleAsleep(falling);
  }
  EXPECT_FALSE(slept_in_flight);
  // Landed (no restitution) and still for 20 steps: asleep, on the ground.
  for (int k = 0; k < 200; ++k) w.step();
  EXPECT_TRUE(w.particleAsleep(falling));
  EXPECT_NEAR(w.particles().x[falling].z(), 0.2, 2e-3);
  // The resting particle is in the wake region: never asleep.
  EXPECT_FALSE(w.particleAsleep(resting));
  EXPECT_EQ(w.stats().sleeping, 1u);
  // Off again: everything wakes.
  w.settings().sleep_speed = 0.0;
  w.step();
  EXPECT_FALSE(w.particleAsleep(falling));
  EXPECT_EQ(w.stats().sleeping, 0u);
}

}  // namespace
}  // namespace berm_sim
