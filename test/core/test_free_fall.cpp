// Verification 1: free fall and projectile against the closed form.
#include <gtest/gtest.h>

#include <cstdio>

#include "world_fixtures.h"

namespace berm_sim {

// Symplectic Euler gives x_n = x0 + v0 t + g t^2/2 + g h t/2 exactly; the
// O(h) term is the scheme's known error, so the test checks both the
// closed form within that bound and the bound itself.
TEST(FreeFall, ParticleProjectileMatchesClosedForm) {
  World::Settings s;
  s.h = 1e-3;
  World w(s);
  const Vec3 x0(0, 0, 100), v0(3, -2, 10);
  w.particles().add(x0, 0.1, 2600.0, 0, v0);
  const int steps = 2000;
  for (int i = 0; i < steps; ++i) w.step();
  const double t = steps * s.h;
  const Vec3 exact = x0 + v0 * t + 0.5 * s.gravity * t * t;
  const Vec3 err = w.particles().x[0] - exact;
  EXPECT_LT(err.norm(), 0.5 * 9.81 * s.h * t + 1e-9);
  EXPECT_NEAR(err.z(), 0.5 * s.gravity.z() * s.h * t, 1e-9);  // the scheme's g h t / 2
  EXPECT_NEAR(err.x(), 0.0, 1e-9);
  EXPECT_NEAR((w.particles().v[0] - (v0 + s.gravity * t)).norm(), 0.0, 1e-9);
  std::printf("free fall: position error %.6e m after %g s (scheme's g h t / 2 = %.6e m)\n", err.norm(), t,
              0.5 * 9.81 * s.h * t);
}

TEST(FreeFall, SpinningBoxKeepsMomentumAndEnergyOfRotation) {
  World::Settings s;
  s.h = 1e-3;
  s.gravity = Vec3::Zero();
  World w(s);
  Body b;
  b.mass = 10.0;
  b.inertia = boxInertia(b.mass, Vec3(0.5, 0.3, 0.1));
  b.w = Vec3(0.1, 5.0, 0.05);  // near the intermediate axis: tumbling
  b.v = Vec3(1, 2, 3);
  const auto id = w.addBody(b);
  const Vec3 L0 = b.pose.rot * (b.inertia * (b.pose.rot.conjugate() * b.w));
  const double e0 = w.kineticEnergy();
  for (int i = 0; i < 3000; ++i) w.step();
  const Body& r = w.body(id);
  const Mat3 R = r.pose.rot.toRotationMatrix();
  const Vec3 L = R * r.inertia * R.transpose() * r.w;
  EXPECT_NEAR((r.pose.pos - Vec3(3, 6, 9)).norm(), 0.0, 1e-9);
  // The implicit gyroscopic step dissipates slightly; 1 % over 3 s.
  EXPECT_LT((L - L0).norm() / L0.norm(), 1e-2);
  EXPECT_LT(std::abs(w.kineticEnergy() - e0) / e0, 1e-2);
}

}  // namespace berm_sim

namespace berm_sim {

// Blow-up detection (README "Blow-ups"): a heavy heap released from rest is
// not a runaway (one step of gravity on 1,000 t at h = 5 ms gives ~1.2 kJ,
// which an absolute threshold of 1 kJ took for one), while a thousandfold
// energy jump within a step is reported.
TEST(FreeFall, HeavyReleaseIsNoBlowUpButAnEnergyJumpIs) {
  World::Settings s;
  s.h = 5e-3;
  {
    World w(s);
    for (int i = 0; i < 100; ++i)  // 100 x 10 t, well apart
      w.particles().add(Vec3(3.0 * i, 0, 10), 1.0, 10000.0 / (4.0 / 3.0 * M_PI), 0);
    EXPECT_NO_THROW(w.step());
    EXPECT_GT(w.stats().kinetic_energy, 1000.0);  // above the old absolute threshold
  }
  {
    World w(s);
    Body b;
    b.mass = 1000.0;
    b.inertia = boxInertia(b.mass, Vec3(0.5, 0.5, 0.5));
    b.pose.pos = Vec3(0, 0, 10);
    const std::uint32_t id = w.addBody(b);
    w.step();
    w.body(id).force = Vec3(1.5e7, 0, 0);  // 75 m/s in one step: 2.8 MJ
    try {
      w.step();
      ADD_FAILURE() << "no blow-up reported";
    } catch (const NumericalBlowUp& e) {
      EXPECT_NE(std::string(e.what()).find("kinetic energy jumped"), std::string::npos) << e.what();
    }
  }
}

}  // namespace berm_sim
