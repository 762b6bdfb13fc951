#include "berm_sim/core/pile_scene.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>

namespace berm_sim {

ContactMaterial PileSpec::tableSixMaterial() {
  ContactMaterial m;
  m.elasticity = 1e10;
  m.restitution = 0.3;
  m.friction = 0.5;
  m.rolling = 0.2;
  return m;
}

std::vector<double> samplePileDiameters(const PileSpec& spec) {
  std::mt19937_64 rng(spec.seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> d(spec.count);
  const double k = spec.exponent;
  for (double& di : d) {
    const double x = u(rng);
    if (k == 0.0) {
      di = spec.d_min + x * (spec.d_max - spec.d_min);
    } else if (std::abs(k - 1.0) < 1e-12) {
      di = spec.d_min * std::pow(spec.d_max / spec.d_min, x);
    } else {
      // Inverse CDF of p(d) ~ d^-k on [d_min, d_max].
      const double a = std::pow(spec.d_min, 1.0 - k), b = std::pow(spec.d_max, 1.0 - k);
      di = std::pow(a + x * (b - a), 1.0 / (1.0 - k));
    }
  }
  return d;
}

void buildPile(World& w, const PileSpec& spec, std::vector<double> diameters,
               const std::vector<Vec3>& centres) {
  auto& mats = w.materials();
  const auto rock = mats.addMaterial("rock");
  const auto wall = mats.addMaterial("pile_wall");
  mats.setPair(rock, rock, spec.material);
  mats.setPair(rock, wall, spec.material);
  const double L = spec.box_side;
  const Vec3 normals[5] = {Vec3::UnitZ(), Vec3::UnitX(), -Vec3::UnitX(), Vec3::UnitY(), -Vec3::UnitY()};
  const double offsets[5] = {0.0, 0.0, -L, 0.0, -L};
  for (int k = 0; k < 5; ++k) {
    Shape s;
    s.type = ShapeType::Plane;
    s.plane.normal = normals[k];
    s.plane.offset = offsets[k];
    s.material = wall;
    w.addShape(0, s);
  }
  if (diameters.empty()) diameters = samplePileDiameters(spec);
  auto& p = w.particles();
  p.reserve(p.size() + diameters.size());
  if (!centres.empty()) {
    if (centres.size() != diameters.size()) throw std::invalid_argument("buildPile: centres and diameters differ in size");
    for (std::size_t i = 0; i < centres.size(); ++i) p.add(centres[i], 0.5 * diameters[i], spec.density, rock);
    return;
  }
  std::sort(diameters.begin(), diameters.end(), std::greater<double>());
  std::mt19937_64 rng(spec.seed ^ 0x9e3779b97f4a7c15ull);
  std::uniform_real_distribution<double> jitter(-1.0, 1.0);
  std::size_t i = 0;
  double z = 0.0;
  while (i < diameters.size()) {
    const double s = 1.02 * diameters[i];  // the layer's largest particle sets its spacing
    const int n_side = std::max(1, static_cast<int>(std::floor(L / s)));
    const double margin = 0.5 * (L - n_side * s);
    for (int a = 0; a < n_side && i < diameters.size(); ++a) {
      for (int b = 0; b < n_side && i < diameters.size(); ++b, ++i) {
        const double slack = 0.5 * (s - diameters[i]);
        const Vec3 c(margin + (a + 0.5) * s + slack * jitter(rng), margin + (b + 0.5) * s + slack * jitter(rng),
                     z + 0.5 * s);
        p.add(c, 0.5 * diameters[i], spec.density, rock);
      }
    }
    z += s;
  }
}

double pileHeight(const World& w) {
  double top = 0.0;
  const auto& p = w.particles();
  for (std::size_t i = 0; i < p.size(); ++i) top = std::max(top, p.x[i].z() + p.radius[i]);
  return top;
}

double maxOverlap(const World& w) {
  double m = 0.0;
  for (const auto& c : w.sphereContacts()) m = std::max(m, c.depth);
  return m;
}

std::size_t particlesOutsideBox(const World& w, double L) {
  const double tol = 1e-3;
  std::size_t n = 0;
  const auto& p = w.particles();
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3& x = p.x[i];
    const double r = p.radius[i] - tol;
    if (x.z() < r || x.x() < r || x.y() < r || x.x() > L - r || x.y() > L - r) ++n;
  }
  return n;
}

void readParticleFile(const std::string& path, std::vector<Vec3>& centres, std::vector<double>& diameters) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open particle file");
  centres.clear();
  diameters.clear();
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    double x, y, z, d;
    if (!(ls >> x >> y >> z >> d) || !(d > 0.0) || !std::isfinite(x + y + z + d)) {
      throw std::runtime_error(path + ":" + std::to_string(lineno) +
                               ": expected 'x y z diameter' with a positive diameter");
    }
    centres.emplace_back(x, y, z);
    diameters.push_back(d);
  }
  if (centres.empty()) throw std::runtime_error(path + ": no particles");
}

}  // namespace berm_sim
