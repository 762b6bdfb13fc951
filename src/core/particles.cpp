#include "berm_sim/core/particles.h"

#include <algorithm>
#include <cmath>
#include <numeric>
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

namespace {

template <typename T>
void permuteVector(std::vector<T>& v, const std::vector<std::uint32_t>& order) {
  std::vector<T> out(v.size());
  for (std::size_t i = 0; i < order.size(); ++i) out[i] = v[order[i]];
  v.swap(out);
}

}  // namespace

void Particles::permute(const std::vector<std::uint32_t>& order) {
  const std::size_t n = size();
  std::vector<std::uint8_t> seen(n, 0);
  bool ok = order.size() == n;
  for (std::size_t i = 0; ok && i < n; ++i) {
    ok = order[i] < n && !seen[order[i]];
    if (ok) seen[order[i]] = 1;
  }
  if (!ok) throw std::invalid_argument("Particles::permute: not a permutation of the particles");
  permuteVector(x, order);
  permuteVector(v, order);
  permuteVector(w, order);
  permuteVector(radius, order);
  permuteVector(inv_mass, order);
  permuteVector(inv_inertia, order);
  permuteVector(material, order);
}

std::vector<std::uint32_t> longestAxisOrder(const Particles& p) {
  const std::size_t n = p.size();
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  if (n == 0) return order;
  Vec3 lo = p.x[0], hi = p.x[0];
  for (const Vec3& x : p.x) {
    lo = lo.cwiseMin(x);
    hi = hi.cwiseMax(x);
  }
  int axis = 0;
  (hi - lo).maxCoeff(&axis);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::uint32_t a, std::uint32_t b) { return p.x[a][axis] < p.x[b][axis]; });
  return order;
}

}  // namespace berm_sim
