// The batched sphere-contact kernel (SphereBatch, solver_batch.cpp) against
// the scalar one (solveSphereContact): every lane must give the scalar
// kernel's impulses and velocities bit for bit, for particle-particle and
// particle-body contacts, with and without rolling resistance, with fixed
// particles, sliding (friction on the Coulomb disc), separating and
// penetrating contacts, and in a partly filled (padded) batch.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <random>

#include "berm_sim/core/solver.h"

namespace berm_sim {
namespace {

constexpr double kRegularization = 1e-6;  // friction_regularization of the contacts

bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

bool sameBits(const Vec3& a, const Vec3& b) {
  return sameBits(a.x(), b.x()) && sameBits(a.y(), b.y()) && sameBits(a.z(), b.z());
}

/// 2 n entities: particle i's partner is particle n + i (so no two contacts
/// share a movable particle, as within a colour).
SolverBodies randomBodies(std::uint32_t n, std::mt19937_64& g) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  SolverBodies s;
  s.num_particles = 2 * n;
  s.m.resize(2 * n);
  s.movable.assign(2 * n, 1);
  for (std::uint32_t i = 0; i < 2 * n; ++i) {
    s.m[i].v = Vec3(u(g), u(g), u(g));
    s.m[i].w = Vec3(u(g), u(g), u(g)) * 5.0;
    s.m[i].inv_mass = 1.0 / (50.0 + 40.0 * u(g));
    s.m[i].inv_inertia = s.m[i].inv_mass / (0.4 * 0.01);
    if (i % 7 == 3) {  // a fixed particle
      s.m[i].inv_mass = 0.0;
      s.m[i].inv_inertia = 0.0;
      s.movable[i] = 0;
    }
  }
  return s;
}

/// A contact between entities a and b of s, its diagonals from their masses
/// (as World makes them: the batch rebuilds the tangents and diagonals).
SphereContact randomContact(std::uint32_t a, std::uint32_t b, int kind, const SolverBodies& s,
                            std::mt19937_64& g) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), p(0.0, 1.0);
  SphereContact c;
  c.a = a;
  c.b = b;
  c.b_particle = kind % 3 != 0;  // every third against a (kinematic) body
  setSphereContactFrame(c, Vec3(u(g), u(g), u(g)).normalized());
  // Coefficients rounded to float, as World makes them (SphereBatch stores floats).
  c.ra = roundCoefficient(0.05 + 0.1 * p(g));
  c.rb = c.b_particle ? roundCoefficient(0.05 + 0.1 * p(g)) : 0.0;
  c.ub = Vec3(u(g), u(g), u(g));
  c.wb = Vec3(u(g), u(g), u(g));
  c.rhs_n = roundCoefficient(0.5 * u(g));  // separating or penetrating
  c.sigma_n = roundCoefficient(1e-6 * p(g));
  const double imb = c.b_particle ? s.m[b].inv_mass : 0.0, iib = c.b_particle ? s.m[b].inv_inertia : 0.0;
  setSphereContactDiagonals(c, s.m[a].inv_mass, s.m[a].inv_inertia, imb, iib, kRegularization);
  c.mu = roundCoefficient(kind % 4 == 1 ? 0.05 : 0.6);  // some slide on the disc
  c.rolling_bound = kind % 5 == 2 ? 0.0 : roundCoefficient(0.2 * 0.07);  // some without rolling resistance
  c.spin_bound = kind % 7 == 3 ? 0.0 : roundCoefficient(3e-3);           // some without spin friction
  for (double& l : c.lambda) l = 0.3 * u(g);
  c.lambda[0] = std::abs(c.lambda[0]);
  return c;
}

/// A scene of n random contacts, contact i between entity i and entity n + i,
/// packed lane by lane into batches with `set()` (the last batch padded).
struct BatchScene {
  SolverBodies bodies;
  std::vector<SphereContact> contacts;
  std::vector<SphereBatch> batches;
  std::vector<SphereBodyLanes> body_lanes;
};

BatchScene randomBatchScene(std::uint32_t n, std::mt19937_64& g) {
  BatchScene sc;
  sc.bodies = randomBodies(n, g);
  for (std::uint32_t i = 0; i < n; ++i) sc.contacts.push_back(randomContact(i, n + i, static_cast<int>(i), sc.bodies, g));
  sc.batches.resize((n + kSphereBatchLanes - 1) / kSphereBatchLanes);
  for (std::uint32_t i = 0; i < n; ++i) sc.batches[i / kSphereBatchLanes].set(i % kSphereBatchLanes, sc.contacts[i], sc.body_lanes);
  return sc;
}

using SweepFn = double (*)(SphereBatch*, SphereBatch*, const SphereBodyLanes*, double, SolverBodies&,
                           const ActiveSweep*, std::uint64_t*);

/// Sweeps 203 random contacts three times with the scalar kernel and with
/// `sweep_fn`, and expects the same bits everywhere.
void expectBatchedMatchesScalar(SweepFn sweep_fn) {
  std::mt19937_64 g(7);
  constexpr std::uint32_t n = 4 * 50 + 3;  // the last batch holds 3 of 4 lanes
  BatchScene sc = randomBatchScene(n, g);
  SolverBodies& scalar = sc.bodies;
  SolverBodies batched = scalar;
  const std::vector<SphereContact>& cs = sc.contacts;
  std::vector<SphereBatch>& batches = sc.batches;
  const std::vector<SphereBodyLanes>& body_lanes = sc.body_lanes;
  ASSERT_FALSE(body_lanes.empty());
  ASSERT_EQ(batches.back().lanes, n % kSphereBatchLanes);
  batches.back().pad();

  // Three sweeps each, so that warm impulses and projections both occur.
  std::vector<SphereContact> ref = cs;
  double change_scalar = 0.0, change_batched = 0.0;
  for (int sweep = 0; sweep < 3; ++sweep) {
    change_scalar = 0.0;
    for (auto& c : ref) change_scalar = std::max(change_scalar, solveSphereContact(c, scalar));
    change_batched =
        sweep_fn(batches.data(), batches.data() + batches.size(), body_lanes.data(), kRegularization, batched, nullptr, nullptr);
  }
  EXPECT_TRUE(sameBits(change_scalar, change_batched)) << change_scalar << " vs " << change_batched;
  EXPECT_GT(change_scalar, 0.0);

  int projected = 0, sliding = 0;
  for (std::uint32_t i = 0; i < n; ++i) {
    SphereContact got = cs[i];
    batches[i / kSphereBatchLanes].getImpulses(i % kSphereBatchLanes, got);
    for (int k = 0; k < kContactRows; ++k) {
      EXPECT_TRUE(sameBits(got.lambda[k], ref[i].lambda[k]))
          << "contact " << i << " row " << k << ": " << got.lambda[k] << " vs " << ref[i].lambda[k];
    }
    const double lt = std::hypot(ref[i].lambda[1], ref[i].lambda[2]);
    if (ref[i].lambda[0] == 0.0) ++projected;
    if (lt > 0.0 && std::abs(lt - ref[i].mu * ref[i].lambda[0]) < 1e-12 * (1.0 + lt)) ++sliding;
  }
  // The scene exercises the projections, not only the interior.
  EXPECT_GT(projected, 5);
  EXPECT_GT(sliding, 5);
  for (std::uint32_t e = 0; e < 2 * n; ++e) {
    EXPECT_TRUE(sameBits(batched.m[e].v, scalar.m[e].v)) << "entity " << e;
    EXPECT_TRUE(sameBits(batched.m[e].w, scalar.m[e].w)) << "entity " << e;
    // The kernel writes whole (v, inv_mass) and (w, inv_inertia) halves back.
    EXPECT_TRUE(sameBits(batched.m[e].inv_mass, scalar.m[e].inv_mass)) << "entity " << e;
    EXPECT_TRUE(sameBits(batched.m[e].inv_inertia, scalar.m[e].inv_inertia)) << "entity " << e;
  }
}

TEST(SolverBatch, EveryLaneMatchesTheScalarKernelBitForBit) {
  // The kernel this CPU runs (the AVX2 copy where it has AVX2).
  std::printf("batched kernel on this CPU: %s\n", sphereBatchKernelUsesAvx2() ? "AVX2" : "baseline");
  expectBatchedMatchesScalar(sweepSphereBatches);
}

TEST(SolverBatch, TheBaselineKernelMatchesTheScalarKernelToo) {
  // The copy for CPUs without AVX2, run here whatever this CPU has.
  expectBatchedMatchesScalar(sweepSphereBatchesBaseline);
}

TEST(SolverBatch, TheWarmStartOfABatchMovesTheVelocitiesAsItsContacts) {
  // applySphereBatchImpulses (World's warm start, from the packed batches)
  // against applySphereContactImpulse contact by contact: the same bits, and
  // a fixed particle b (every 7th entity) is left as it is.
  std::mt19937_64 g(11);
  constexpr std::uint32_t n = 4 * 30 + 2;
  BatchScene sc = randomBatchScene(n, g);
  SolverBodies& scalar = sc.bodies;
  SolverBodies batched = scalar;
  const std::vector<SphereContact>& cs = sc.contacts;
  std::vector<SphereBatch>& batches = sc.batches;
  batches.back().pad();
  const SolverBodies before = scalar;
  for (const SphereContact& c : cs) applySphereContactImpulse(c, scalar);
  applySphereBatchImpulses(batches.data(), batches.data() + batches.size(), batched);
  int fixed_b = 0, changed = 0;
  for (std::uint32_t e = 0; e < 2 * n; ++e) {
    EXPECT_TRUE(sameBits(batched.m[e].v, scalar.m[e].v)) << "entity " << e;
    EXPECT_TRUE(sameBits(batched.m[e].w, scalar.m[e].w)) << "entity " << e;
    if (e >= n && !scalar.movable[e] && cs[e - n].b_particle) ++fixed_b;
  }
  for (std::uint32_t i = 0; i < n; ++i) changed += !sameBits(batched.m[i].v, before.m[i].v);
  EXPECT_GT(fixed_b, 3) << "the scene has fixed particle partners";
  EXPECT_GT(changed, int(n) / 2) << "the impulses moved the particles";
}

TEST(SolverBatch, EachContactAloneGivesTheScalarResidual) {
  // The batch rebuilds the residual scales dn, dt, dr from the masses; the
  // sweep returns only the largest change, so compare contact by contact
  // (each alone in a batch): which row's change is the largest differs from
  // contact to contact, so a wrong scale of any row shows.
  std::mt19937_64 g(5);
  constexpr std::uint32_t n = 60;
  SolverBodies scalar = randomBodies(n, g);
  SolverBodies batched = scalar;
  int normal_largest = 0, other_largest = 0;
  for (std::uint32_t i = 0; i < n; ++i) {
    SphereContact c = randomContact(i, n + i, static_cast<int>(i), scalar, g);
    SphereContact ref = c;
    SphereBatch b;
    std::vector<SphereBodyLanes> body_lanes;
    b.set(0, c, body_lanes);
    b.pad();
    const double expected = solveSphereContact(ref, scalar);
    const double got = sweepSphereBatches(&b, &b + 1, body_lanes.data(), kRegularization, batched);
    EXPECT_TRUE(sameBits(got, expected)) << "contact " << i << ": " << got << " vs " << expected;
    const double normal_change = std::abs(ref.lambda[0] - c.lambda[0]) * ref.dn;
    (sameBits(normal_change, expected) ? normal_largest : other_largest) += 1;
  }
  // Both kinds occur, so the friction and rolling scales are checked too.
  EXPECT_GT(normal_largest, 3);
  EXPECT_GT(other_largest, 3);
}

TEST(SolverBatch, PaddingLanesWriteNothing) {
  // One real contact in a batch of four: the three padding lanes sit on the
  // same particle with zero coefficients. Written back, they would put that
  // particle's velocity from before the update over lane 0's result. Both
  // copies of the kernel (the one this CPU runs and the baseline).
  for (SweepFn sweep_fn : {&sweepSphereBatches, &sweepSphereBatchesBaseline}) {
    std::mt19937_64 g(11);
    SolverBodies batched = randomBodies(4, g);
    const SolverBodies before = batched;
    SolverBodies scalar = batched;
    SphereContact c = randomContact(1, 5, 1, batched, g);
    c.rhs_n = roundCoefficient(0.4);  // approaching: lane 0 changes both particles
    SphereContact ref = c;
    SphereBatch b;
    std::vector<SphereBodyLanes> body_lanes;
    b.set(0, c, body_lanes);
    b.pad();
    EXPECT_EQ(b.lanes, 1);
    const double change = sweep_fn(&b, &b + 1, body_lanes.data(), kRegularization, batched, nullptr, nullptr);
    EXPECT_TRUE(sameBits(change, solveSphereContact(ref, scalar)));
    EXPECT_GT(change, 0.0);
    EXPECT_NE(batched.m[1].v, before.m[1].v);
    for (std::size_t e = 0; e < batched.size(); ++e) {
      EXPECT_TRUE(sameBits(batched.m[e].v, scalar.m[e].v)) << "entity " << e;
      EXPECT_TRUE(sameBits(batched.m[e].w, scalar.m[e].w)) << "entity " << e;
    }
  }
}

}  // namespace
}  // namespace berm_sim

namespace berm_sim {

TEST(SolverBatch, AnActiveSweepSweepsTheDueBatchesOnlyAndMarksWhatChanged) {
  // The rule of ActiveSweep (solver.h), on both copies of the kernel: in a
  // sweep that is not the step's first, a batch is swept only if one of its
  // lanes' particles (a, or b where b is a particle) carries the number of
  // the sweep before or of this one; a swept lane that changed by more than
  // the threshold marks its movable particles with this sweep's number, the
  // others keep their marks.
  for (SweepFn sweep_fn : {&sweepSphereBatches, &sweepSphereBatchesBaseline}) {
    std::mt19937_64 g(23);
    constexpr std::uint32_t n = 4 * 12;
    BatchScene sc = randomBatchScene(n, g);
    const std::vector<SphereBatch> before = sc.batches;
    std::vector<std::uint32_t> stamp(2 * n, 0);
    ActiveSweep a;
    a.stamp = stamp.data();
    a.sweep = 7;
    a.all = false;
    a.threshold = 1e-3;
    // Due: batch 1 by its a of lane 2 (the sweep before), batch 4 by its b
    // of lane 1 (this sweep, a colour before), batch 6 by an a marked in
    // the sweep before last only (not due), batch 9 by a b that is a body
    // (not a particle: not due).
    stamp[sc.batches[1].a[2]] = 6;
    ASSERT_TRUE(sc.batches[4].b_particle[1]);
    stamp[sc.batches[4].b[1]] = 7;
    stamp[sc.batches[6].a[0]] = 5;
    int body_lane = -1;
    for (int l = 0; l < kSphereBatchLanes; ++l)
      if (!sc.batches[9].b_particle[l]) body_lane = l;
    ASSERT_GE(body_lane, 0);
    stamp[sc.batches[9].b[body_lane]] = 7;  // an entity index the batch does not treat as a particle
    const std::vector<std::uint32_t> marks_before = stamp;
    std::uint64_t skipped = 0;
    SolverBodies s = sc.bodies;
    sweep_fn(sc.batches.data(), sc.batches.data() + sc.batches.size(), sc.body_lanes.data(), kRegularization, s, &a,
             &skipped);
    EXPECT_EQ(skipped, sc.batches.size() - 2);
    for (std::size_t k = 0; k < sc.batches.size(); ++k) {
      const bool due = k == 1 || k == 4;
      bool changed = false;
      for (int r = 0; r < kContactRows; ++r)
        for (int l = 0; l < kSphereBatchLanes; ++l) changed |= !sameBits(sc.batches[k].lambda[r][l], before[k].lambda[r][l]);
      EXPECT_EQ(changed, due) << "batch " << k;
    }
    // Marks: written only on the swept batches' movable particles (this
    // sweep's number), every other entity keeps its mark.
    int marked = 0;
    for (std::uint32_t e = 0; e < 2 * n; ++e) {
      if (stamp[e] == marks_before[e]) continue;
      EXPECT_EQ(stamp[e], 7u) << "entity " << e;
      bool in_swept = false;
      for (std::size_t k : {std::size_t(1), std::size_t(4)})
        for (int l = 0; l < sc.batches[k].lanes; ++l)
          in_swept |= sc.batches[k].a[l] == e || (sc.batches[k].b_particle[l] && sc.batches[k].b[l] == e);
      EXPECT_TRUE(in_swept) << "entity " << e << " marked outside the swept batches";
      EXPECT_TRUE(sc.bodies.m[e].inv_mass > 0.0 || sc.bodies.m[e].inv_inertia > 0.0) << "a fixed particle marked";
      ++marked;
    }
    EXPECT_GT(marked, 0);
    // The step's first sweep (all) sweeps every batch.
    a.all = true;
    skipped = 0;
    sweep_fn(sc.batches.data(), sc.batches.data() + sc.batches.size(), sc.body_lanes.data(), kRegularization, s, &a,
             &skipped);
    EXPECT_EQ(skipped, 0u);
  }
}

}  // namespace berm_sim
