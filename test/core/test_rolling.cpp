// Verification 4: sphere on an incline with rolling resistance.
// At rest for tan(theta) < mu_r; else a = (5/7) g (sin theta - mu_r cos theta).
#include <gtest/gtest.h>

#include <cstdio>

#include "world_fixtures.h"

namespace berm_sim {
namespace {

struct Incline {
  double displacement;  // along the slope after the run [m]
  double acceleration;  // measured over the second half [m/s^2]
};

Incline runIncline(double theta, double mu_r) {
  ContactMaterial m;
  m.friction = 1.0;  // enough to roll without slipping
  m.rolling = mu_r;
  m.restitution = 0.0;
  World w = test::groundWorld(m);
  // Tilting gravity instead of the plane keeps the geometry trivial.
  w.settings().gravity = 9.81 * Vec3(std::sin(theta), 0.0, -std::cos(theta));
  const double r = 0.1;
  w.particles().add(Vec3(0, 0, r), r, 2600.0, w.materials().id("rock"));
  const int n = 1000;
  for (int i = 0; i < n; ++i) w.step();
  const double v1 = w.particles().v[0].x();
  for (int i = 0; i < n; ++i) w.step();
  const double v2 = w.particles().v[0].x();
  return {w.particles().x[0].x(), (v2 - v1) / (n * w.settings().h)};
}

}  // namespace

TEST(Rolling, StaysAtRestBelowTheRollingAngle) {
  const double mu_r = 0.2;
  const double theta = std::atan(0.9 * mu_r);
  const Incline r = runIncline(theta, mu_r);
  EXPECT_LT(std::abs(r.displacement), 1e-4) << "moved " << r.displacement << " m";
  std::printf("rolling: tan(theta) = 0.9 mu_r: moved %.3e m in 2 s\n", r.displacement);
}

TEST(Rolling, AccelerationAboveTheRollingAngle) {
  const double mu_r = 0.2;
  for (double factor : {1.5, 3.0}) {
    const double theta = std::atan(factor * mu_r);
    const Incline r = runIncline(theta, mu_r);
    const double expected = 5.0 / 7.0 * 9.81 * (std::sin(theta) - mu_r * std::cos(theta));
    EXPECT_NEAR(r.acceleration / expected, 1.0, 0.03) << "tan(theta) = " << factor << " mu_r";
    std::printf("rolling: tan(theta) = %.1f mu_r: acceleration / (5/7) g (sin - mu_r cos) = %.4f\n", factor,
                r.acceleration / expected);
  }
}

TEST(Rolling, WithoutRollingResistanceRollsAtFiveSevenths) {
  const double theta = 0.1;
  const Incline r = runIncline(theta, 0.0);
  EXPECT_NEAR(r.acceleration / (5.0 / 7.0 * 9.81 * std::sin(theta)), 1.0, 0.01);
}

}  // namespace berm_sim
