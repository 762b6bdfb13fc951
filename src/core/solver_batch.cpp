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
// The function is compiled twice (target_clones): for AVX2 and for the
// baseline x86-64 (SSE2); the loader picks one for the CPU. Neither clone
// uses FMA (-ffp-contract=off for this file), so both give the same bits.
#include <algorithm>
#include <cmath>
#include <cstring>

#include "berm_sim/core/solver.h"

namespace berm_sim {

static_assert(sizeof(SphereBatch) == 512, "SphereBatch: 8 cache lines per four contacts");

namespace {

// Everything below is inlined into the clones of sweepSphereBatches, so that
// each clone gets its own instruction set.
#define BERM_SIM_LANES inline __attribute__((always_inline))

constexpr int W = kSphereBatchLanes;
typedef double vd __attribute__((vector_size(W * sizeof(double))));
typedef long long vm __attribute__((vector_size(W * sizeof(long long))));

BERM_SIM_LANES vd load(const double* p) {
  vd v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
BERM_SIM_LANES void store(double* p, vd v) { std::memcpy(p, &v, sizeof v); }
/// Four stored float coefficients, widened (exactly) to doubles.
typedef float vf __attribute__((vector_size(W * sizeof(float))));
BERM_SIM_LANES vd load(const float* p) {
  vf v;
  std::memcpy(&v, p, sizeof v);
  return __builtin_convertvector(v, vd);
}
BERM_SIM_LANES vd splat(double x) { return vd{} + x; }
BERM_SIM_LANES vd select(vm m, vd a, vd b) { return m ? a : b; }
// std::max(a, b) is (a < b) ? b : a; std::min(a, b) is (b < a) ? b : a.
BERM_SIM_LANES vd vmax(vd a, vd b) { return select(a < b, b, a); }
BERM_SIM_LANES vd vabs(vd a) {
  vd r;
  for (int l = 0; l < W; ++l) r[l] = std::abs(a[l]);
  return r;
}
BERM_SIM_LANES vd vsqrt(vd a) {
  vd r;
  for (int l = 0; l < W; ++l) r[l] = std::sqrt(a[l]);
  return r;
}

struct V3 {
  vd x, y, z;
};
BERM_SIM_LANES V3 load3(const double (&p)[3][W]) { return {load(p[0]), load(p[1]), load(p[2])}; }
BERM_SIM_LANES V3 load3(const float (&p)[3][W]) { return {load(p[0]), load(p[1]), load(p[2])}; }
BERM_SIM_LANES V3 operator+(const V3& a, const V3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
BERM_SIM_LANES V3 operator-(const V3& a, const V3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
BERM_SIM_LANES V3 operator*(vd s, const V3& a) { return {s * a.x, s * a.y, s * a.z}; }
BERM_SIM_LANES vd dot(const V3& a, const V3& b) { return (a.x * b.x + a.y * b.y) + a.z * b.z; }

/// projectDisc of solver_pgs.cpp, lane by lane. The square root and the
/// division are skipped when no lane lies outside its disc (the common case
/// for sticking contacts); the lanes inside keep (x, y) either way.
BERM_SIM_LANES void projectDisc(vd& x, vd& y, vd r) {
  const vd n2 = x * x + y * y;
  const vm outside = n2 > r * r;
  bool any = false;
  for (int l = 0; l < W; ++l) any |= outside[l] != 0;
  if (!any) return;
  const vd s = select(n2 > 0.0, r / vsqrt(n2), splat(0.0));
  x = select(outside, x * s, x);
  y = select(outside, y * s, y);
}

/// Gathers the velocities and inverse masses of entity e[l] of every lane.
BERM_SIM_LANES void gather(const SolverBodies& s, const std::uint32_t* e, V3& v, V3& w, vd& im, vd& ii) {
  for (int l = 0; l < W; ++l) {
    const EntityMotion& m = s.m[e[l]];
    v.x[l] = m.v.x();
    v.y[l] = m.v.y();
    v.z[l] = m.v.z();
    w.x[l] = m.w.x();
    w.y[l] = m.w.y();
    w.z[l] = m.w.z();
    im[l] = m.inv_mass;
    ii[l] = m.inv_inertia;
  }
}

BERM_SIM_LANES double batchKernel(SphereBatch& c, const SphereBodyLanes* body_lanes, vd reg, SolverBodies& s) {
  V3 va, wa, vb, wb;
  vd ima, iia, imb = splat(0.0), iib = splat(0.0);
  gather(s, c.a, va, wa, ima, iia);
  {
    V3 ub = {splat(0.0), splat(0.0), splat(0.0)}, wbc = ub;
    if (c.body_lanes != SphereBatch::kNoBodyLanes) {
      const SphereBodyLanes& bl = body_lanes[c.body_lanes];
      ub = load3(bl.ub);
      wbc = load3(bl.wb);
    }
    V3 vp = ub, wp = wbc;
    vd imp = splat(0.0), iip = splat(0.0);
    bool any = false;
    for (int l = 0; l < W; ++l) any |= c.b_particle[l] != 0;
    if (any) {
      gather(s, c.b, vp, wp, imp, iip);
      vm is_p;
      for (int l = 0; l < W; ++l) is_p[l] = c.b_particle[l] ? -1 : 0;
      vp = {select(is_p, vp.x, ub.x), select(is_p, vp.y, ub.y), select(is_p, vp.z, ub.z)};
      wp = {select(is_p, wp.x, wbc.x), select(is_p, wp.y, wbc.y), select(is_p, wp.z, wbc.z)};
      imb = select(is_p, imp, imb);
      iib = select(is_p, iip, iib);
    }
    vb = vp;
    wb = wp;
  }
  const V3 n = load3(c.n), t1 = load3(c.t1);
  // t2 = n x t1, Eigen's cross product (orthonormalBasis).
  const V3 t2 = {n.y * t1.z - n.z * t1.y, n.z * t1.x - n.x * t1.z, n.x * t1.y - n.y * t1.x};
  const vd ra = load(c.ra), rb = load(c.rb);
  // The regularisations and residual scales, as setSphereContactDiagonals
  // computes them.
  const vd dt0 = ((ima + imb) + (ra * ra) * iia) + (rb * rb) * iib, dr0 = iia + iib;
  const vd sigma_t = reg * dt0, sigma_r = reg * dr0;
  const vd dn = (ima + imb) + load(c.sigma_n);
  const vd dt = dt0 + sigma_t;
  const vd dr = dr0 + sigma_r;
  vd change;

  // Normal row: (D + Sigma) dl = rhs - G v - Sigma lambda, lambda >= 0.
  {
    const vd un = dot(n, va - vb);
    const vd old = load(c.lambda[0]);
    const vd nl = vmax(splat(0.0), old + (load(c.rhs_n) - un - load(c.sigma_n) * old) * load(c.inv_dn));
    const vd dl = nl - old;
    store(c.lambda[0], nl);
    va = va + (ima * dl) * n;
    vb = vb - (imb * dl) * n;
    change = vabs(dl) * dn;
  }
  const vd ln = load(c.lambda[0]);

  // Friction rows on the Coulomb disc.
  {
    const V3 dv = va - vb;
    const vd ut1 = dot(t1, dv) - ra * dot(wa, t2) - rb * dot(wb, t2);
    const vd ut2 = dot(t2, dv) + ra * dot(wa, t1) + rb * dot(wb, t1);
    const vd o1 = load(c.lambda[1]), o2 = load(c.lambda[2]);
    const vd sig = sigma_t, inv = load(c.inv_dt);
    vd l1 = o1 - (ut1 + sig * o1) * inv;
    vd l2 = o2 - (ut2 + sig * o2) * inv;
    projectDisc(l1, l2, load(c.mu) * ln);
    const vd d1 = l1 - o1, d2 = l2 - o2;
    store(c.lambda[1], l1);
    store(c.lambda[2], l2);
    const V3 p = d1 * t1 + d2 * t2;
    const V3 ang = d2 * t1 - d1 * t2;
    va = va + ima * p;
    wa = wa + (iia * ra) * ang;
    vb = vb - imb * p;
    wb = wb + (iib * rb) * ang;
    change = vmax(change, vmax(vabs(d1), vabs(d2)) * dt);
  }

  // Rolling and twisting rows, in the lanes with rolling resistance.
  {
    const vd rbound = load(c.rolling_bound);
    const vm rolling = rbound > 0.0;
    const V3 dw = wa - wb;
    const vd o3 = load(c.lambda[3]), o4 = load(c.lambda[4]), o5 = load(c.lambda[5]);
    const vd sig = sigma_r, inv = load(c.inv_dr);
    vd l3 = o3 - (dot(t1, dw) + sig * o3) * inv;
    vd l4 = o4 - (dot(t2, dw) + sig * o4) * inv;
    vd l5 = o5 - (dot(n, dw) + sig * o5) * inv;
    const vd bound = rbound * ln;
    projectDisc(l3, l4, bound);
    // std::clamp(v, lo, hi) is v < lo ? lo : (hi < v ? hi : v).
    l5 = select(l5 < -bound, -bound, select(bound < l5, bound, l5));
    l3 = select(rolling, l3, o3);
    l4 = select(rolling, l4, o4);
    l5 = select(rolling, l5, o5);
    const V3 m = (l3 - o3) * t1 + (l4 - o4) * t2 + (l5 - o5) * n;
    store(c.lambda[3], l3);
    store(c.lambda[4], l4);
    store(c.lambda[5], l5);
    const V3 wa2 = wa + iia * m, wb2 = wb - iib * m;
    wa = {select(rolling, wa2.x, wa.x), select(rolling, wa2.y, wa.y), select(rolling, wa2.z, wa.z)};
    wb = {select(rolling, wb2.x, wb.x), select(rolling, wb2.y, wb.y), select(rolling, wb2.z, wb.z)};
    const vd mmax = vmax(vmax(vabs(m.x), vabs(m.y)), vabs(m.z));
    change = select(rolling, vmax(change, mmax * dr), change);
  }

  double ch = 0.0;
  for (int l = 0; l < c.lanes; ++l) {
    ch = std::max(ch, change[l]);
    if (ima[l] > 0.0 || iia[l] > 0.0) {
      EntityMotion& m = s.m[c.a[l]];
      m.v = Vec3(va.x[l], va.y[l], va.z[l]);
      m.w = Vec3(wa.x[l], wa.y[l], wa.z[l]);
    }
    if (c.b_particle[l] && (imb[l] > 0.0 || iib[l] > 0.0)) {
      EntityMotion& m = s.m[c.b[l]];
      m.v = Vec3(vb.x[l], vb.y[l], vb.z[l]);
      m.w = Vec3(wb.x[l], wb.y[l], wb.z[l]);
    }
  }
  return ch;
}

}  // namespace

void SphereBatch::set(int l, const SphereContact& c, std::vector<SphereBodyLanes>& blocks) {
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
  for (int k = 0; k < 6; ++k) lambda[k][l] = c.lambda[k];
  a[l] = c.a;
  b[l] = c.b;
  b_particle[l] = c.b_particle;
  if (!c.b_particle) {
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
  lanes = static_cast<std::uint8_t>(std::max<int>(lanes, l + 1));
}

void SphereBatch::pad() {
  // Zero coefficients on a real entity; padding lanes are never written back.
  for (int p = lanes; p < W; ++p) {
    n[0][p] = n[1][p] = n[2][p] = 0.0f;
    t1[0][p] = t1[1][p] = t1[2][p] = 0.0f;
    ra[p] = rb[p] = rhs_n[p] = sigma_n[p] = inv_dn[p] = 0.0f;
    inv_dt[p] = inv_dr[p] = mu[p] = rolling_bound[p] = 0.0f;
    for (int k = 0; k < 6; ++k) lambda[k][p] = 0.0;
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
  for (int k = 0; k < 6; ++k) c.lambda[k] = lambda[k][l];
}

std::uint32_t SolverProblem::numSphereContacts() const {
  std::uint32_t n = sphere_contacts ? static_cast<std::uint32_t>(sphere_contacts->size()) : 0;
  if (sphere_batches) {
    for (const SphereBatch& b : *sphere_batches) n += b.lanes;
  }
  return n;
}

__attribute__((target_clones("avx2", "default")))
double sweepSphereBatches(SphereBatch* begin, SphereBatch* end, const SphereBodyLanes* body_lanes,
                          double friction_regularization, SolverBodies& s) {
  double change = 0.0;
  const vd reg = splat(friction_regularization);
  for (SphereBatch* c = begin; c != end; ++c) change = std::max(change, batchKernel(*c, body_lanes, reg, s));
  return change;
}

}  // namespace berm_sim
