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
  /// Reorders the particles: new particle i is old particle order[i] (order
  /// must be a permutation of 0 ... size() - 1; throws otherwise).
  void permute(const std::vector<std::uint32_t>& order);
};

/// The particles sorted by their centre's coordinate along the longest side
/// of their bounding box (ties keep their index order). The solver sweeps
/// contacts in particle order and gives each thread a contiguous share of
/// every colour, so in this order each thread works on its own slab of the
/// particles, which stays in that core's cache instead of moving between
/// cores after every colour. Measured on the default S2 berm (docs/physics.md,
/// "Threads and reproducibility"); a Z order (Morton) curve did worse there.
std::vector<std::uint32_t> longestAxisOrder(const Particles& p);

}  // namespace berm_sim
