// A settling pile of spheres in an open box: the reference scene of the core
// verification test, the benchmark and the core demo.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "berm_sim/core/world.h"

namespace berm_sim {

struct PileSpec {
  std::size_t count = 10000;     // particles
  double d_min = 0.06;           // smallest diameter [m]
  double d_max = 0.7;            // largest diameter [m]
  /// Number density of diameters p(d) ~ d^-exponent on [d_min, d_max];
  /// 0 = uniform by count.
  double exponent = 3.0;
  double box_side = 6.0;         // floor is box_side x box_side [m]
  double density = 2600.0;       // [kg/m^3] (model.md section 2)
  std::uint64_t seed = 1;
  ContactMaterial material = tableSixMaterial();

  /// Particle-particle contact parameters of model.md Table 6.
  static ContactMaterial tableSixMaterial();
};

/// Diameters sampled for the spec (deterministic for the seed).
std::vector<double> samplePileDiameters(const PileSpec& spec);

/// Adds the box (floor z = 0 and four walls as planes) and the particles,
/// released from rest on a layered lattice: sorted by size, largest at the
/// bottom, each layer spaced by its largest diameter plus 2 %, with a small
/// seeded jitter. `diameters` overrides the sampled ones; `centres` (same
/// size) overrides the lattice.
void buildPile(World& w, const PileSpec& spec, std::vector<double> diameters = {},
               const std::vector<Vec3>& centres = {});

/// Height of the highest particle top [m].
double pileHeight(const World& w);
/// Largest overlap among the current sphere contacts [m].
double maxOverlap(const World& w);
/// Number of particles outside the box (beyond a tolerance of 1 mm).
std::size_t particlesOutsideBox(const World& w, double box_side);

/// Reads `x y z diameter` lines (SI). Throws std::runtime_error naming the
/// file and line on bad input.
void readParticleFile(const std::string& path, std::vector<Vec3>& centres, std::vector<double>& diameters);

}  // namespace berm_sim
