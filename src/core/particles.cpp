#include "berm_sim/core/particles.h"

#include <cmath>
#include <stdexcept>

namespace berm_sim {

void Particles::reserve(std::size_t n) {
  x.reserve(n);
  v.reserve(n);
  w.reserve(n);
  radius.reserve(n);
  inv_mass.reserve(n);
  inv_inertia.reserve(n);
  material.reserve(n);
}

std::uint32_t Particles::add(const Vec3& pos, double r, double density, std::uint16_t mat,
                             const Vec3& vel) {
  if (!(r > 0.0) || !pos.allFinite()) {
    throw std::invalid_argument("Particles::add: radius must be positive and position finite");
  }
  x.push_back(pos);
  v.push_back(vel);
  w.push_back(Vec3::Zero());
  radius.push_back(r);
  if (density > 0.0) {
    const double m = density * 4.0 / 3.0 * M_PI * r * r * r;
    inv_mass.push_back(1.0 / m);
    inv_inertia.push_back(1.0 / (0.4 * m * r * r));
  } else {
    inv_mass.push_back(0.0);
    inv_inertia.push_back(0.0);
  }
  material.push_back(mat);
  return static_cast<std::uint32_t>(x.size() - 1);
}

void Particles::clear() {
  x.clear();
  v.clear();
  w.clear();
  radius.clear();
  inv_mass.clear();
  inv_inertia.clear();
  material.clear();
}

}  // namespace berm_sim
