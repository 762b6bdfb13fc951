// The batched sphere-contact kernel, included by solver_batch.cpp once per
// instruction set (see there). The includer defines
//   BERM_SIM_KERNEL_NS      the namespace of this copy,
//   BERM_SIM_KERNEL_TARGET  the function attribute of its instruction set
//                           (e.g. __attribute__((target("avx2"))), or nothing),
//   BERM_SIM_KERNEL_AVX2    1 where the copy may use AVX2 intrinsics.
// Everything here is inlined into BERM_SIM_KERNEL_NS::sweep, so that each
// copy gets its own instruction set.

namespace BERM_SIM_KERNEL_NS {

#define BERM_SIM_LANES BERM_SIM_KERNEL_TARGET inline __attribute__((always_inline))

constexpr int W = kSphereBatchLanes;
static_assert(W == 4, "transpose4, gather and scatter move four lanes");
typedef double vd __attribute__((vector_size(W * sizeof(double))));
typedef long long vm __attribute__((vector_size(W * sizeof(long long))));

BERM_SIM_LANES vd load(const double* p) {
  vd v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
BERM_SIM_LANES void store(double* p, vd v) { std::memcpy(p, &v, sizeof v); }
/// Four stored float coefficients, widened (exactly) to doubles. GCC 12
/// lowers __builtin_convertvector from 4 floats to 4 doubles as two halves
/// through the stack even for AVX, hence the intrinsic there.
#if BERM_SIM_KERNEL_AVX2
BERM_SIM_LANES vd load(const float* p) { return vd(_mm256_cvtps_pd(_mm_loadu_ps(p))); }
#else
typedef float vf __attribute__((vector_size(W * sizeof(float))));
BERM_SIM_LANES vd load(const float* p) {
  vf v;
  std::memcpy(&v, p, sizeof v);
  return __builtin_convertvector(v, vd);
}
#endif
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

/// Transposes the 4 x 4 block of rows r0..r3 into its columns c0..c3 (its
/// own inverse): c_k[l] = r_l[k].
// Lane shuffle of two vectors, lanes 0-3 from a, 4-7 from b: GCC's
// __builtin_shuffle takes a mask vector, clang's __builtin_shufflevector the
// indices (clang builds the sanitizer and fuzz targets); the same lanes either way.
#if defined(__clang__)
#define BERM_SIM_SHUFFLE(a, b, i, j, k, l) __builtin_shufflevector(a, b, i, j, k, l)
#else
#define BERM_SIM_SHUFFLE(a, b, i, j, k, l) __builtin_shuffle(a, b, vm{i, j, k, l})
#endif
BERM_SIM_LANES void transpose4(vd r0, vd r1, vd r2, vd r3, vd& c0, vd& c1, vd& c2, vd& c3) {
  const vd t0 = BERM_SIM_SHUFFLE(r0, r1, 0, 4, 2, 6);
  const vd t1 = BERM_SIM_SHUFFLE(r0, r1, 1, 5, 3, 7);
  const vd t2 = BERM_SIM_SHUFFLE(r2, r3, 0, 4, 2, 6);
  const vd t3 = BERM_SIM_SHUFFLE(r2, r3, 1, 5, 3, 7);
  c0 = BERM_SIM_SHUFFLE(t0, t2, 0, 1, 4, 5);
  c1 = BERM_SIM_SHUFFLE(t1, t3, 0, 1, 4, 5);
  c2 = BERM_SIM_SHUFFLE(t0, t2, 2, 3, 6, 7);
  c3 = BERM_SIM_SHUFFLE(t1, t3, 2, 3, 6, 7);
}

/// The two 32-byte halves of entity e's EntityMotion line, as four doubles
/// each: (v, inv_mass) at byte 0 and (w, inv_inertia) at byte 32.
BERM_SIM_LANES vd loadHalf(const SolverBodies& s, std::uint32_t e, int half) {
  vd v;
  std::memcpy(&v, reinterpret_cast<const unsigned char*>(&s.m[e]) + 32 * half, sizeof v);
  return v;
}
BERM_SIM_LANES void storeHalf(SolverBodies& s, std::uint32_t e, int half, vd v) {
  std::memcpy(reinterpret_cast<unsigned char*>(&s.m[e]) + 32 * half, &v, sizeof v);
}

/// Gathers the velocities and inverse masses of entity e[l] of every lane:
/// the two halves of each lane's EntityMotion line, transposed.
BERM_SIM_LANES void gather(const SolverBodies& s, const std::uint32_t* e, V3& v, V3& w, vd& im, vd& ii) {
  transpose4(loadHalf(s, e[0], 0), loadHalf(s, e[1], 0), loadHalf(s, e[2], 0), loadHalf(s, e[3], 0), v.x, v.y, v.z, im);
  transpose4(loadHalf(s, e[0], 1), loadHalf(s, e[1], 1), loadHalf(s, e[2], 1), loadHalf(s, e[3], 1), w.x, w.y, w.z, ii);
}

/// Writes lane l's v, w back to entity e[l] (with the inverse masses im, ii
/// it was gathered with, unchanged) if keep[l].
BERM_SIM_LANES void scatter(SolverBodies& s, const std::uint32_t* e, const bool* keep, const V3& v, const V3& w, vd im,
                            vd ii) {
  vd r[W], q[W];
  transpose4(v.x, v.y, v.z, im, r[0], r[1], r[2], r[3]);
  transpose4(w.x, w.y, w.z, ii, q[0], q[1], q[2], q[3]);
  for (int l = 0; l < W; ++l) {
    if (!keep[l]) continue;
    storeHalf(s, e[l], 0, r[l]);
    storeHalf(s, e[l], 1, q[l]);
  }
}

BERM_SIM_LANES double batchKernel(SphereBatch& c, const SphereBodyLanes* body_lanes, vd reg, SolverBodies& s,
                                  const ActiveSweep* active) {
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

  // Rolling rows (tangent plane only), in the lanes with rolling resistance.
  {
    const vd rbound = load(c.rolling_bound);
    const vm rolling = rbound > 0.0;
    const V3 dw = wa - wb;
    const vd o3 = load(c.lambda[3]), o4 = load(c.lambda[4]);
    const vd sig = sigma_r, inv = load(c.inv_dr);
    vd l3 = o3 - (dot(t1, dw) + sig * o3) * inv;
    vd l4 = o4 - (dot(t2, dw) + sig * o4) * inv;
    projectDisc(l3, l4, rbound * ln);
    l3 = select(rolling, l3, o3);
    l4 = select(rolling, l4, o4);
    const vd d3 = l3 - o3, d4 = l4 - o4;
    const V3 m = d3 * t1 + d4 * t2;
    store(c.lambda[3], l3);
    store(c.lambda[4], l4);
    const V3 wa2 = wa + iia * m, wb2 = wb - iib * m;
    wa = {select(rolling, wa2.x, wa.x), select(rolling, wa2.y, wa.y), select(rolling, wa2.z, wa.z)};
    wb = {select(rolling, wb2.x, wb.x), select(rolling, wb2.y, wb.y), select(rolling, wb2.z, wb.z)};
    change = select(rolling, vmax(change, vmax(vabs(d3), vabs(d4)) * dr), change);
  }

  // Spin row about the normal, in the lanes with spin friction.
  {
    const vd sb = load(c.spin_bound);
    const vm spin = sb > 0.0;
    const vd o5 = load(c.lambda[5]);
    vd l5 = o5 - (dot(n, wa - wb) + sigma_r * o5) * load(c.inv_dr);
    const vd bound = sb * ln;
    // std::clamp(v, lo, hi) is v < lo ? lo : (hi < v ? hi : v).
    l5 = select(l5 < -bound, -bound, select(bound < l5, bound, l5));
    l5 = select(spin, l5, o5);
    const vd d5 = l5 - o5;
    store(c.lambda[5], l5);
    const V3 wa2 = wa + (iia * d5) * n, wb2 = wb - (iib * d5) * n;
    wa = {select(spin, wa2.x, wa.x), select(spin, wa2.y, wa.y), select(spin, wa2.z, wa.z)};
    wb = {select(spin, wb2.x, wb.x), select(spin, wb2.y, wb.y), select(spin, wb2.z, wb.z)};
    change = select(spin, vmax(change, vabs(d5) * dr), change);
  }

  double ch = 0.0;
  bool keep_a[W], keep_b[W];
  for (int l = 0; l < W; ++l) {
    const bool real = l < c.lanes;
    if (real) ch = std::max(ch, change[l]);
    keep_a[l] = real && (ima[l] > 0.0 || iia[l] > 0.0);
    keep_b[l] = real && c.b_particle[l] && (imb[l] > 0.0 || iib[l] > 0.0);
  }
  scatter(s, c.a, keep_a, va, wa, ima, iia);
  scatter(s, c.b, keep_b, vb, wb, imb, iib);
  if (active && ch > active->threshold) {
    // Only movable entities are marked: a colour's batches share none, so
    // no two threads write one stamp.
    for (int l = 0; l < W; ++l) {
      if (!(change[l] > active->threshold)) continue;
      if (keep_a[l]) active->mark(c.a[l]);
      if (keep_b[l]) active->mark(c.b[l]);
    }
  }
  return ch;
}

/// True if a lane's particle had a contact change in the sweep before or
/// earlier in this one (ActiveSweep::due); static entities are never marked.
BERM_SIM_LANES bool batchDue(const SphereBatch& c, const ActiveSweep& active) {
  for (int l = 0; l < c.lanes; ++l) {
    if (active.due(c.a[l]) || (c.b_particle[l] && active.due(c.b[l]))) return true;
  }
  return false;
}

BERM_SIM_KERNEL_TARGET double sweep(SphereBatch* begin, SphereBatch* end, const SphereBodyLanes* body_lanes,
                                    double friction_regularization, SolverBodies& s, const ActiveSweep* active,
                                    std::uint64_t* skipped) {
  double change = 0.0;
  std::uint64_t skips = 0;
  const bool select_due = active && !active->all;
  const vd reg = splat(friction_regularization);
  // The entities of the batch kPrefetchAhead places on are prefetched: at
  // 100,000 particles their lines are mostly outside the caches, and the
  // batches alone show the order in which they will be needed.
  constexpr std::ptrdiff_t kPrefetchAhead = 4;
  for (SphereBatch* c = begin; c != end; ++c) {
    if (end - c > kPrefetchAhead) {
      const SphereBatch& next = c[kPrefetchAhead];
      for (int l = 0; l < W; ++l) {
        __builtin_prefetch(&s.m[next.a[l]]);
        __builtin_prefetch(&s.m[next.b[l]]);
      }
    }
    if (select_due && !batchDue(*c, *active)) {
      ++skips;
      continue;
    }
    change = std::max(change, batchKernel(*c, body_lanes, reg, s, active));
  }
  if (skipped) *skipped += skips;
  return change;
}

#undef BERM_SIM_LANES
#undef BERM_SIM_SHUFFLE

}  // namespace BERM_SIM_KERNEL_NS
