// Small scene builders shared by the core tests.
#pragma once

#include <cmath>

#include "berm_sim/core/world.h"

namespace berm_sim::test {

/// World with one static ground plane z = 0 on the world body (shape
/// material `ground`), particle material `rock`, the given pair parameters.
inline World groundWorld(const ContactMaterial& rock_ground, const ContactMaterial& rock_rock = {},
                         double h = 1e-3, const Vec3& plane_normal = Vec3::UnitZ()) {
  World::Settings s;
  s.h = h;
  World w(s);
  const auto rock = w.materials().addMaterial("rock");
  const auto ground = w.materials().addMaterial("ground");
  w.materials().setPair(rock, ground, rock_ground);
  w.materials().setPair(rock, rock, rock_rock);
  Shape plane;
  plane.type = ShapeType::Plane;
  plane.plane.normal = plane_normal.normalized();
  plane.plane.offset = 0.0;
  plane.material = ground;
  w.addShape(0, plane);
  return w;
}

inline double sphereMass(double r, double density) { return density * 4.0 / 3.0 * M_PI * r * r * r; }

}  // namespace berm_sim::test
