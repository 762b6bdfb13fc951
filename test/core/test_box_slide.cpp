// Verification 3: a box sliding on a plane decelerates at mu g.
#include <gtest/gtest.h>

#include <cstdio>

#include "world_fixtures.h"

namespace berm_sim {

TEST(BoxSlide, DecelerationAndStoppingDistance) {
  ContactMaterial m;
  m.friction = 0.3;
  m.restitution = 0.0;
  m.linear = true;
  m.elasticity = 1e9;
  World w = test::groundWorld(m);
  const auto steel = w.materials().id("rock");
  Body b;
  b.name = "box";
  b.mass = 100.0;
  const Vec3 half(0.5, 0.4, 0.2);
  b.inertia = boxInertia(b.mass, half);
  b.pose.pos = Vec3(0, 0, half.z());
  const double v0 = 5.0;
  b.v = Vec3(v0, 0, 0);
  const auto id = w.addBody(b);
  Shape s;
  s.type = ShapeType::Box;
  s.half_extents = half;
  s.material = steel;
  w.addShape(id, s);

  // Deceleration measured over 0.5 s of steady sliding.
  for (int i = 0; i < 100; ++i) w.step();
  const double va = w.body(id).v.x();
  for (int i = 0; i < 500; ++i) w.step();
  const double vb = w.body(id).v.x();
  const double decel = (va - vb) / (500 * w.settings().h);
  EXPECT_NEAR(decel / (m.friction * 9.81), 1.0, 0.02);
  for (int i = 0; i < 3000 && w.body(id).v.x() > 1e-6; ++i) w.step();
  const double distance = w.body(id).pose.pos.x();
  const double expected = v0 * v0 / (2 * m.friction * 9.81);
  EXPECT_NEAR(distance / expected, 1.0, 0.02) << "stopped after " << distance << " m";
  EXPECT_NEAR(w.body(id).v.norm(), 0.0, 1e-3);
  std::printf("box slide: deceleration / (mu g) = %.4f, stopping distance / analytic = %.4f\n",
              decel / (m.friction * 9.81), distance / expected);
  EXPECT_LT(std::abs(w.body(id).pose.pos.y()), 1e-9);  // disc friction: no curving
}

}  // namespace berm_sim
