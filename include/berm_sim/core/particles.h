// Spherical particles stored as flat arrays (structure of arrays).
#pragma once

#include <cstdint>
#include <vector>

#include "berm_sim/core/math.h"

namespace berm_sim {

/// Rigid spheres: the granular material. Orientation is not stored (a sphere's
/// contacts do not depend on it); the angular velocity is.
struct Particles {
  std::vector<Vec3> x;                 // (n) centre position [m]
  std::vector<Vec3> v;                 // (n) linear velocity [m/s]
  std::vector<Vec3> w;                 // (n) angular velocity [rad/s]
  std::vector<double> radius;          // (n) [m]
  std::vector<double> inv_mass;        // (n) [1/kg]; 0 = fixed particle
  std::vector<double> inv_inertia;     // (n) [1/(kg m^2)], solid sphere 5/(2 m r^2)
  std::vector<std::uint16_t> material; // (n) MaterialTable id

  std::size_t size() const { return x.size(); }
  void reserve(std::size_t n);
  /// Adds a solid sphere of the given density [kg/m^3]; density <= 0 adds a
  /// fixed (immovable) particle. Returns its index.
  std::uint32_t add(const Vec3& pos, double r, double density, std::uint16_t mat = 0,
                    const Vec3& vel = Vec3::Zero());
  double mass(std::size_t i) const { return inv_mass[i] > 0 ? 1.0 / inv_mass[i] : 0.0; }
  void clear();
};

}  // namespace berm_sim
