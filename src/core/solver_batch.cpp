// The sphere-contact PGS kernel on SphereBatch: kSphereBatchLanes contacts of
// one colour updated together with vector arithmetic (GCC vector
// extensions: four doubles, one AVX register, or two SSE2 registers).
//
// The lanes do exactly the arithmetic of the scalar kernel
// (sphereContactKernel in solver_pgs.cpp), operation for operation and in the
// same order (Eigen's 3-vector dot product is (x0 y0 + x1 y1) + x2 y2), and
// IEEE add, multiply, divide and square root round the same in scalar and
// vector registers, so a contact gets the same result in a batch as alone:
// the batching changes speed, not results. Row maths: Servin et al. 2014
// (IJNME 97), velocity-based NDEM with SPOOK rows (Lacoursiere 2007).
//
// The batch stores only what is not cheap to derive (solver.h): t2 = n x t1,
// the friction and rolling regularisations and the residual scales are
// rebuilt from the masses with the arithmetic of setSphereContactFrame and
// setSphereContactDiagonals (defined here, so that both are compiled with the
// same flags), and the coefficients are stored as floats (made
// float-representable where the contacts are made, so widening them back is
// exact). At 100,000 particles the sweep streams more than the last-level
// cache holds, and the smaller batch (512 instead of 1,216 bytes per four
// contacts) made the sweep faster there (bench/README.md, 2026-12-17).
//
// The kernel (solver_batch_kernel.inc) is compiled twice into this file: for
// AVX2 (functions with target("avx2"), on x86) and for the baseline
// instruction set; sweepSphereBatches picks one for the CPU at the first
// call. Neither uses FMA (-ffp-contract=off for this file, and target("avx2")
// does not enable it), so both give the same bits (test SolverBatch.*).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define BERM_SIM_HAVE_AVX2_KERNEL 1
#else
#define BERM_SIM_HAVE_AVX2_KERNEL 0
#endif

#include "berm_sim/core/solver.h"

namespace berm_sim {

static_assert(sizeof(SphereBatch) == 512, "SphereBatch: 8 cache lines per four contacts");
// gather() and scatter() move each half of an EntityMotion as four doubles.
static_assert(sizeof(EntityMotion) == 64 && offsetof(EntityMotion, inv_mass) == 24 && offsetof(EntityMotion, w) == 32 &&
                  offsetof(EntityMotion, inv_inertia) == 56,
              "EntityMotion: (v, inv_mass) and (w, inv_inertia), four doubles each");

namespace {

#if BERM_SIM_HAVE_AVX2_KERNEL
#define BERM_SIM_KERNEL_NS avx2
#define BERM_SIM_KERNEL_TARGET __attribute__((target("avx2")))
#define BERM_SIM_KERNEL_AVX2 1
#include "solver_batch_kernel.inc"
#undef BERM_SIM_KERNEL_NS
#undef BERM_SIM_KERNEL_TARGET
#undef BERM_SIM_KERNEL_AVX2
#endif

#define BERM_SIM_KERNEL_NS baseline
#define BERM_SIM_KERNEL_TARGET
#define BERM_SIM_KERNEL_AVX2 0
#include "solver_batch_kernel.inc"
#undef BERM_SIM_KERNEL_NS
#undef BERM_SIM_KERNEL_TARGET
#undef BERM_SIM_KERNEL_AVX2

}  // namespace

void SphereBatch::set(int l, const SphereContact& c, std::vector<SphereBodyLanes>& blocks) {
  setLane(l, c);
  if (!c.b_particle) setBodyLane(l, c, blocks);
  lanes = static_cast<std::uint8_t>(std::max<int>(lanes, l + 1));
}

void SphereBatch::setLane(int l, const SphereContact& c) {
  // The coefficients are float-representable (setSphereContactFrame,
  // setSphereContactDiagonals, roundCoefficient): the casts are exact.
  for (int k = 0; k < 3; ++k) {
    n[k][l] = static_cast<float>(c.n[k]);
    t1[k][l] = static_cast<float>(c.t1[k]);
  }
  ra[l] = static_cast<float>(c.ra);
  rb[l] = static_cast<float>(c.rb);
  rhs_n[l] = static_cast<float>(c.rhs_n);
  sigma_n[l] = static_cast<float>(c.sigma_n);
  inv_dn[l] = static_cast<float>(c.inv_dn);
  inv_dt[l] = static_cast<float>(c.inv_dt);
  inv_dr[l] = static_cast<float>(c.inv_dr);
  mu[l] = static_cast<float>(c.mu);
  rolling_bound[l] = static_cast<float>(c.rolling_bound);
  spin_bound[l] = static_cast<float>(c.spin_bound);
  for (int k = 0; k < kContactRows; ++k) lambda[k][l] = c.lambda[k];
  a[l] = c.a;
  b[l] = c.b;
  b_particle[l] = c.b_particle;
}

void SphereBatch::setBodyLane(int l, const SphereContact& c, std::vector<SphereBodyLanes>& blocks) {
  if (body_lanes == kNoBodyLanes) {
    body_lanes = static_cast<std::uint32_t>(blocks.size());
    blocks.emplace_back();  // value-initialised: zero velocities
  }
  SphereBodyLanes& bl = blocks[body_lanes];
  for (int k = 0; k < 3; ++k) {
    bl.ub[k][l] = c.ub[k];
    bl.wb[k][l] = c.wb[k];
  }
}

void SphereBatch::pad() {
  // Zero coefficients on a real entity; padding lanes are never written back.
  for (int p = lanes; p < W; ++p) {
    n[0][p] = n[1][p] = n[2][p] = 0.0f;
    t1[0][p] = t1[1][p] = t1[2][p] = 0.0f;
    ra[p] = rb[p] = rhs_n[p] = sigma_n[p] = inv_dn[p] = 0.0f;
    inv_dt[p] = inv_dr[p] = mu[p] = rolling_bound[p] = spin_bound[p] = 0.0f;
    for (int k = 0; k < kContactRows; ++k) lambda[k][p] = 0.0;
    a[p] = b[p] = a[0];
    b_particle[p] = 0;
  }
}

void setSphereContactFrame(SphereContact& c, const Vec3& n) {
  // Component by component through roundCoefficient (GCC 12 folded the
  // round trip of Eigen's cast<float>().cast<double>() away for two of three
  // components).
  c.n = Vec3(roundCoefficient(n.x()), roundCoefficient(n.y()), roundCoefficient(n.z()));
  Vec3 t1, t2;
  orthonormalBasis(c.n, t1, t2);
  c.t1 = Vec3(roundCoefficient(t1.x()), roundCoefficient(t1.y()), roundCoefficient(t1.z()));
  c.t2 = c.n.cross(c.t1);
}

void setSphereContactDiagonals(SphereContact& c, double ima, double iia, double imb, double iib,
                               double friction_regularization) {
  const double dn = ima + imb;
  const double dt = ((ima + imb) + (c.ra * c.ra) * iia) + (c.rb * c.rb) * iib;
  const double dr = iia + iib;
  c.dn = dn + c.sigma_n;
  c.inv_dn = roundCoefficient(1.0 / c.dn);
  c.sigma_t = friction_regularization * dt;
  c.dt = dt + c.sigma_t;
  c.inv_dt = dt > 0.0 ? roundCoefficient(1.0 / c.dt) : 0.0;
  c.sigma_r = friction_regularization * dr;
  c.dr = dr + c.sigma_r;
  c.inv_dr = dr > 0.0 ? roundCoefficient(1.0 / c.dr) : 0.0;
}

void SphereBatch::getImpulses(int l, SphereContact& c) const {
  for (int k = 0; k < kContactRows; ++k) c.lambda[k] = lambda[k][l];
}

void applySphereBatchImpulses(const SphereBatch* begin, const SphereBatch* end, SolverBodies& s) {
  // Streams the batches the warm start has just packed (in colour order)
  // instead of picking the contacts out of the key-ordered list.
  for (const SphereBatch* b = begin; b != end; ++b) {
    for (int l = 0; l < b->lanes; ++l) {
      const Vec3 n(b->n[0][l], b->n[1][l], b->n[2][l]);
      const Vec3 t1(b->t1[0][l], b->t1[1][l], b->t1[2][l]);
      const Vec3 t2 = n.cross(t1);
      const double l0 = b->lambda[0][l], l1 = b->lambda[1][l], l2 = b->lambda[2][l];
      const double l3 = b->lambda[3][l], l4 = b->lambda[4][l], l5 = b->lambda[5][l];
      const Vec3 p = l0 * n + l1 * t1 + l2 * t2;
      const Vec3 ang = l2 * t1 - l1 * t2;
      const Vec3 m = l3 * t1 + l4 * t2 + l5 * n;
      EntityMotion& ea = s.m[b->a[l]];
      ea.v += ea.inv_mass * p;
      ea.w += ea.inv_inertia * (double(b->ra[l]) * ang + m);
      if (!b->b_particle[l]) continue;
      // A particle that cannot move may be shared within a colour: not written.
      EntityMotion& eb = s.m[b->b[l]];
      if (!(eb.inv_mass > 0.0 || eb.inv_inertia > 0.0)) continue;
      eb.v -= eb.inv_mass * p;
      eb.w += eb.inv_inertia * (double(b->rb[l]) * ang - m);
    }
  }
}

std::uint32_t SolverProblem::numSphereContacts() const {
  std::uint32_t n = sphere_contacts ? static_cast<std::uint32_t>(sphere_contacts->size()) : 0;
  if (sphere_batches) {
    for (const SphereBatch& b : *sphere_batches) n += b.lanes;
  }
  return n;
}

double sweepSphereBatches(SphereBatch* begin, SphereBatch* end, const SphereBodyLanes* body_lanes,
                          double friction_regularization, SolverBodies& s, const ActiveSweep* active,
                          std::uint64_t* skipped) {
#if BERM_SIM_HAVE_AVX2_KERNEL
  static const bool has_avx2 = sphereBatchKernelUsesAvx2();
  if (has_avx2) return avx2::sweep(begin, end, body_lanes, friction_regularization, s, active, skipped);
#endif
  return baseline::sweep(begin, end, body_lanes, friction_regularization, s, active, skipped);
}

double sweepSphereBatchesBaseline(SphereBatch* begin, SphereBatch* end, const SphereBodyLanes* body_lanes,
                                  double friction_regularization, SolverBodies& s, const ActiveSweep* active,
                                  std::uint64_t* skipped) {
  return baseline::sweep(begin, end, body_lanes, friction_regularization, s, active, skipped);
}

bool sphereBatchKernelUsesAvx2() {
#if BERM_SIM_HAVE_AVX2_KERNEL
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") != 0;
#else
  return false;
#endif
}

}  // namespace berm_sim
