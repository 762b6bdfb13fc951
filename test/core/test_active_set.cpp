// Active-set sweeps (WorldSettings::active_threshold, solver.h ActiveSweep):
// a settled pile keeps its static solution, the sweeps skip most of it, a
// strike into it is answered as with full sweeps, and the skipped set is the
// same for any thread count.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "berm_sim/core/pile_scene.h"
#include "pile_fixture.h"

namespace berm_sim {
namespace {

constexpr double kThreshold = 1e-4;  // the run default (run_parameters.h), the tolerance here

PileSpec smallPile(std::uint32_t count = 800) { return verificationPile(count); }

World::Settings settings(int threads) {
  World::Settings s;
  s.h = 1e-3;
  s.iterations = 100;
  s.tolerance = 1e-4;
  s.threads = threads;
  s.adaptive_threads = false;
  return s;
}

double totalMass(const World& w) {
  double m = 0.0;
  for (std::size_t i = 0; i < w.particles().size(); ++i) m += w.particles().mass(i);
  return m;
}

/// Settled: kinetic energy below 1e-6 of M g x 1 m (test_pile.cpp's bound).
double settledEnergy(const World& w) { return 1e-6 * totalMass(w) * 9.81; }

/// A pile built and settled with full sweeps (deterministic: two calls give
/// the same state).
void settle(World& w) {
  buildPile(w, smallPile());
  for (int i = 0; i < 8000; ++i) {
    w.step();
    if (i > 500 && w.kineticEnergy() < settledEnergy(w)) break;
  }
  ASSERT_LT(w.kineticEnergy(), settledEnergy(w)) << "the pile did not settle";
}

/// The vertical impulse of one step that the box (floor and walls) gives
/// the particles [N s].
double boxImpulseZ(const World& w) {
  double z = 0.0;
  for (const SphereContact& c : w.sphereContacts()) {
    if (c.b_particle) continue;
    const Vec3 p = c.lambda[0] * c.n + c.lambda[1] * c.t1 + c.lambda[2] * c.t2;
    z += p.z();
  }
  return z;
}

/// The batch updates made and possible in the sweeps after each step's
/// first (which sweeps every batch), summed over the steps it is given.
struct AfterFirst {
  double made = 0.0, possible = 0.0;
  void add(const World& w) {
    const SolverStats& s = w.stats().solve;
    if (s.iterations < 2) return;  // a one-sweep step has no sweep after the first
    const double per_sweep = double(s.batches_swept + s.batches_skipped) / s.iterations;
    made += double(s.batches_swept) - per_sweep;
    possible += per_sweep * (s.iterations - 1);
  }
  double share() const { return possible > 0.0 ? made / possible : 0.0; }
};

}  // namespace

TEST(ActiveSet, ASettledPileHoldsItsWeightAndIsMostlySkipped) {
  World w(settings(1));
  settle(w);
  w.settings().active_threshold = kThreshold;
  AfterFirst after;
  const int steps = 200;
  for (int i = 0; i < steps; ++i) {
    w.step();
    after.add(w);
  }
  // At rest the box carries the pile's weight: the vertical impulse of a
  // step is M g h (momentum balance), to the residual creep (1 %).
  const double weight_impulse = totalMass(w) * 9.81 * w.settings().h;
  EXPECT_NEAR(boxImpulseZ(w), weight_impulse, 0.01 * weight_impulse);
  // Still at rest.
  EXPECT_LT(w.kineticEnergy(), settledEnergy(w));
  EXPECT_LT(maxOverlap(w), 1e-3);
  // The point of it: after a step's first sweep most batches are skipped.
  const double share = after.share();
  EXPECT_LT(share, 0.5) << "batch updates made at rest after the first sweep";
  EXPECT_GT(w.stats().solve.batches_skipped, 0u);
  std::printf("active set at rest: %.1f %% of the batch updates made, box impulse %.6g against M g h %.6g N s\n",
              100.0 * share, boxImpulseZ(w), weight_impulse);
}

TEST(ActiveSet, AStrikeIntoThePileIsAnsweredAsWithFullSweeps) {
  // The same settled pile twice; one particle on top is struck downwards at
  // 3 m/s (a tyre's speed in the back analysis); 300 steps with full and
  // with active-set sweeps. The struck region is swept as before, the rest
  // stays at rest: the struck particle's velocity 10 ms after the strike
  // agrees to 2 % (or 1 mm/s), and every particle ends within 1 mm of where
  // full sweeps put it.
  World full(settings(1)), active(settings(1));
  settle(full);
  settle(active);
  ASSERT_EQ(full.stateHash(), active.stateHash());
  active.settings().active_threshold = kThreshold;
  std::size_t top = 0;
  for (std::size_t i = 0; i < full.particles().size(); ++i)
    if (full.particles().x[i].z() > full.particles().x[top].z()) top = i;
  for (World* w : {&full, &active}) w->particles().v[top] = Vec3(0.0, 0.0, -3.0);
  AfterFirst after;
  double vf = 0.0, va = 0.0;
  for (int i = 0; i < 300; ++i) {
    full.step();
    active.step();
    after.add(active);
    if (i == 9) {
      vf = full.particles().v[top].norm();
      va = (active.particles().v[top] - full.particles().v[top]).norm();
    }
  }
  double worst = 0.0;
  for (std::size_t i = 0; i < full.particles().size(); ++i)
    worst = std::max(worst, (full.particles().x[i] - active.particles().x[i]).norm());
  EXPECT_LT(worst, 1e-3) << "largest position difference [m]";
  EXPECT_GT(vf, 0.01) << "the struck particle still moves 10 ms after the strike";
  EXPECT_LT(va, std::max(0.02 * vf, 1e-3)) << "velocity difference 10 ms after the strike [m/s]";
  // Some, not all, of the sweeps after the first are made (1 % measured):
  // the struck region is swept, the rest skipped.
  EXPECT_LT(after.share(), 0.9) << "batch updates made after the first sweeps";
  EXPECT_GT(after.share(), 1e-3) << "batch updates made after the first sweeps";
  std::printf("strike: largest position difference %.3g m; after 10 ms the struck particle at %.4g m/s, "
              "differing by %.3g m/s; %.1f %% of the updates after the first sweeps made\n",
              worst, vf, va, 100.0 * after.share());
}

TEST(ActiveSet, TheSkippedSetIsTheSameForAnyThreadCount) {
  auto run = [](int threads) {
    World w(settings(threads));
    w.settings().active_threshold = kThreshold;
    buildPile(w, smallPile(1200));  // colours large enough to be swept in parallel
    std::uint64_t skipped = 0;
    for (int i = 0; i < 600; ++i) {
      w.step();
      skipped += w.stats().solve.batches_skipped;
    }
    return std::make_pair(w.stateHash(), skipped);
  };
  const auto one = run(1), two = run(2);
  EXPECT_EQ(one.first, two.first) << "state hash, 1 vs 2 threads";
  EXPECT_EQ(one.second, two.second) << "batches skipped, 1 vs 2 threads";
  EXPECT_GT(one.second, 0u);
}

}  // namespace berm_sim
