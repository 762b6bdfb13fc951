// ParticleGrid (broadphase_grid.h) against brute force on polydisperse
// particles: findPairs lists exactly the pairs within reach, once each and
// sorted, for any thread count; query lists exactly the particles whose
// boxes overlap the box, for small boxes (the cell walk) and large ones (the
// scan of every particle).
#include <gtest/gtest.h>

#include <random>
#include <utility>
#include <vector>

#include "berm_sim/core/broadphase_grid.h"

namespace berm_sim {
namespace {

struct Cloud {
  std::vector<Vec3> x;
  std::vector<double> r;
};

Cloud cloud(std::size_t n, unsigned seed) {
  // Radii 0.02-0.3 m (a size ratio of 15, like the PSD) in a 3 x 2 x 1 m box.
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Cloud c;
  for (std::size_t i = 0; i < n; ++i) {
    c.x.emplace_back(3.0 * u(rng) - 1.0, 2.0 * u(rng), u(rng));
    c.r.push_back(0.02 + 0.28 * u(rng) * u(rng) * u(rng));
  }
  return c;
}

TEST(ParticleGrid, FindPairsListsExactlyThePairsWithinReach) {
  const Cloud c = cloud(1500, 7);
  const double margin = 0.03;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> expected;
  for (std::uint32_t i = 0; i < c.x.size(); ++i)
    for (std::uint32_t j = i + 1; j < c.x.size(); ++j) {
      const double reach = c.r[i] + c.r[j] + margin;
      if ((c.x[i] - c.x[j]).squaredNorm() < reach * reach) expected.emplace_back(i, j);
    }
  ASSERT_GT(expected.size(), 1000u);
  for (int threads : {1, 2}) {
    ParticleGrid g;
    g.build(c.x, c.r, margin, 0.0, threads);
    std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs;
    g.findPairs(c.x, c.r, margin, pairs, threads);
    EXPECT_EQ(pairs, expected) << threads << " thread(s)";
  }
}

TEST(ParticleGrid, QueryListsExactlyTheParticlesWhoseBoxesOverlap) {
  const Cloud c = cloud(2000, 11);
  const double margin = 0.04;
  ParticleGrid g;
  g.build(c.x, c.r, margin, 0.0, 1);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int small = 0, large = 0;
  for (int k = 0; k < 60; ++k) {
    // Boxes from a few cells to the whole cloud and beyond.
    const double size = k < 40 ? 0.05 + 0.5 * u(rng) : 1.0 + 3.0 * u(rng);
    const Vec3 lo(3.0 * u(rng) - 1.5, 2.0 * u(rng) - 0.5, u(rng) - 0.5);
    const Aabb box{lo, lo + Vec3(size, 0.7 * size, 0.5 * size)};
    std::vector<std::uint32_t> expected;
    for (std::uint32_t i = 0; i < c.x.size(); ++i) {
      const double e = c.r[i] + 0.5 * margin;
      if ((c.x[i].array() - e <= box.hi.array()).all() && (c.x[i].array() + e >= box.lo.array()).all())
        expected.push_back(i);
    }
    (k < 40 ? small : large) += expected.empty() ? 0 : 1;
    std::vector<std::uint32_t> got;
    g.query(box, got);
    EXPECT_EQ(got, expected) << "box " << k << " of size " << size;
  }
  EXPECT_GT(small, 20);  // the cases did find particles
  EXPECT_GT(large, 10);
}

}  // namespace
}  // namespace berm_sim
