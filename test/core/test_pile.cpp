// Verifications 11-12: a polydisperse pile settles; the run is reproducible.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "berm_sim/core/pile_scene.h"
#include "pile_fixture.h"

namespace berm_sim {
namespace {

/// The verification pile: PSD 60-700 mm (dominated in number by small
/// particles), Table 6 contacts. CI runs 3,000 particles; the full 10,000
/// of the verification list run with BERM_SIM_PILE_COUNT=10000 (the box
/// grows with the count so the pile keeps its height).
PileSpec pileSpec() {
  std::uint32_t count = 3000;
  if (const char* n = std::getenv("BERM_SIM_PILE_COUNT")) count = std::strtoul(n, nullptr, 10);
  return verificationPile(count);
}

World::Settings pileSettings(int threads) {
  World::Settings s;
  // NDEM step limit (model.md section 1): h < eps_tol d_min / v_n with
  // eps_tol = 0.02, d_min = 0.06 m, v_n ~ 1 m/s gives 1.2e-3 s.
  s.h = 1e-3;
  s.iterations = 50;
  s.tolerance = 1e-4;
  s.threads = threads;
  return s;
}

}  // namespace

TEST(Pile, PolydisperseSpheresSettle) {
  const PileSpec spec = pileSpec();
  World w(pileSettings(1));
  buildPile(w, spec);
  ASSERT_EQ(w.particles().size(), spec.count);
  double total_mass = 0.0;
  for (std::size_t i = 0; i < w.particles().size(); ++i) total_mass += w.particles().mass(i);
  // Settled: kinetic energy below 1e-6 of the pile's weight times 1 m.
  const double ke_limit = 1e-6 * total_mass * 9.81;
  double ke = 0.0;
  int steps = 0;
  for (; steps < 8000; ++steps) {
    w.step();
    ke = w.kineticEnergy();
    if (steps > 500 && ke < ke_limit) break;
  }
  EXPECT_LT(ke, ke_limit) << "kinetic energy after " << steps << " steps";
  std::printf("pile: %zu particles, %d steps of %g s: KE %.3g J (limit %.3g J), max overlap %.3g m, %zu contacts\n",
              w.particles().size(), steps, w.settings().h, ke, ke_limit, maxOverlap(w), w.sphereContacts().size());
  EXPECT_EQ(particlesOutsideBox(w, spec.box_side), 0u);
  // Overlap allowed by the compliance: Hertz overlap of the smallest pair
  // under the weight of a full column of the pile, ~2e-4 m; 1 mm is the bound.
  EXPECT_LT(maxOverlap(w), 1e-3) << "largest overlap " << maxOverlap(w) << " m";
  // At rest the contact set is stable from step to step (a lost contact
  // every other step was a known bug of other engines with rolling friction).
  const std::size_t n_contacts = w.sphereContacts().size();
  for (int i = 0; i < 20; ++i) {
    w.step();
    EXPECT_NEAR(double(w.sphereContacts().size()), double(n_contacts), 0.01 * n_contacts);
  }
  EXPECT_GT(w.stats().warm_started, 0.95 * w.sphereContacts().size());
}

TEST(Pile, FinalStateHashIsReproducibleAndThreadIndependent) {
  const PileSpec spec = pileSpec();
  auto run = [&](int threads) {
    World w(pileSettings(threads));
    buildPile(w, spec);
    for (int i = 0; i < 600; ++i) w.step();
    return w.stateHash();
  };
  const std::uint64_t a = run(2), b = run(2), c = run(1);
  EXPECT_EQ(a, b) << "same input and thread count";
  EXPECT_EQ(a, c) << "one thread vs two";
  std::printf("pile hash: 2 threads %016llx, again %016llx, 1 thread %016llx\n", (unsigned long long)a,
              (unsigned long long)b, (unsigned long long)c);
}

}  // namespace berm_sim
