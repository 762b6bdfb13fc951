// Particles::permute and longestAxisOrder (particles.h): every array moves
// with its particle, bad permutations are refused, and the order follows
// the bounding box's longest side.
#include <gtest/gtest.h>

#include <stdexcept>

#include "berm_sim/core/particles.h"

namespace berm_sim {
namespace {

Particles strip() {
  // A strip 10 m long in y, 1 m wide in x, particles added out of order.
  Particles p;
  const double ys[] = {7.0, 1.0, 9.5, 4.0, 1.0, 0.5};
  for (int i = 0; i < 6; ++i) {
    p.add(Vec3(0.2 * (i % 5), ys[i], 0.1 * i), 0.1 + 0.01 * i, i == 2 ? 0.0 : 2600.0,
          static_cast<std::uint16_t>(i), Vec3(i, 0, 0));
    p.w.back() = Vec3(0, 0, i);
  }
  return p;
}

TEST(ParticleOrder, LongestAxisOrderSortsAlongTheLongestSideStably) {
  const Particles p = strip();
  const std::vector<std::uint32_t> order = longestAxisOrder(p);
  // y: 7, 1, 9.5, 4, 1, 0.5 -> 0.5 (5), 1 (1), 1 (4), 4 (3), 7 (0), 9.5 (2).
  EXPECT_EQ(order, (std::vector<std::uint32_t>{5, 1, 4, 3, 0, 2}));
}

TEST(ParticleOrder, PermuteMovesEveryArrayWithItsParticle) {
  const Particles p = strip();
  Particles q = p;
  const std::vector<std::uint32_t> order = longestAxisOrder(p);
  q.permute(order);
  ASSERT_EQ(q.size(), p.size());
  for (std::size_t i = 0; i < q.size(); ++i) {
    const std::uint32_t o = order[i];
    EXPECT_EQ(q.x[i], p.x[o]);
    EXPECT_EQ(q.v[i], p.v[o]);
    EXPECT_EQ(q.w[i], p.w[o]);
    EXPECT_EQ(q.radius[i], p.radius[o]);
    EXPECT_EQ(q.inv_mass[i], p.inv_mass[o]);
    EXPECT_EQ(q.inv_inertia[i], p.inv_inertia[o]);
    EXPECT_EQ(q.material[i], p.material[o]);
  }
  EXPECT_EQ(q.inv_mass[5], 0.0);  // the fixed particle (old 2) is last
}

TEST(ParticleOrder, PermuteRefusesWhatIsNotAPermutation) {
  Particles p = strip();
  const Particles before = p;
  EXPECT_THROW(p.permute({0, 1, 2}), std::invalid_argument);            // too short
  EXPECT_THROW(p.permute({0, 1, 2, 3, 4, 4}), std::invalid_argument);   // repeats
  EXPECT_THROW(p.permute({0, 1, 2, 3, 4, 6}), std::invalid_argument);   // out of range
  EXPECT_EQ(p.x, before.x);  // unchanged
  EXPECT_TRUE(longestAxisOrder(Particles()).empty());
}

}  // namespace
}  // namespace berm_sim
