// Projected Gauss-Seidel row kernels and the plain PGS solver.
//
// Each contact is updated as one unit: normal row, then the two friction rows
// projected onto the Coulomb disc |lambda_t| <= mu lambda_n (an isotropic
// cone, no per-axis box, so sliding does not curve), then the two rolling
// rows projected onto the disc |lambda_r| <= mu_r r lambda_n (rolling
// resistance acts on the relative angular velocity in the tangent plane,
// model.md section 1), then the spin row about the normal clamped to the
// friction torque of the Hertz patch, |lambda_s| <= (3 pi / 16) mu a
// lambda_n (hertzSpinFrictionArm). The off-diagonal couplings between rows of
// one contact are resolved by the iterations. The velocity-based form
// follows Servin et al. 2014 (IJNME 97) for NDEM.
#include <algorithm>
#include <cmath>

#include <omp.h>

#include "berm_sim/core/solver.h"
#include "berm_sim/core/colour_queue.h"

namespace berm_sim {
namespace {

/// Scales (x, y) onto the disc of radius r if it lies outside.
inline void projectDisc(double& x, double& y, double r) {
  const double n2 = x * x + y * y;
  if (n2 > r * r) {
    const double s = n2 > 0.0 ? r / std::sqrt(n2) : 0.0;
    x *= s;
    y *= s;
  }
}

}  // namespace

// Inlined into the sweep: the call and its spills cost as much as the maths.
__attribute__((always_inline)) inline double sphereContactKernel(SphereContact& c, SolverBodies& s) {
  Vec3 va = s.m[c.a].v;
  Vec3 wa = s.m[c.a].w;
  const double ima = s.m[c.a].inv_mass;
  const double iia = s.m[c.a].inv_inertia;
  Vec3 vb, wb;
  double imb = 0.0, iib = 0.0;
  if (c.b_particle) {
    vb = s.m[c.b].v;
    wb = s.m[c.b].w;
    imb = s.m[c.b].inv_mass;
    iib = s.m[c.b].inv_inertia;
  } else {
    vb = c.ub;
    wb = c.wb;
  }
  double change = 0.0;

  // Normal row: (D + Sigma) dl = rhs - G v - Sigma lambda, lambda >= 0.
  {
    const double un = c.n.dot(va - vb);
    const double sig = c.sigma_n;
    const double old = c.lambda[0];
    const double nl = std::max(0.0, old + (c.rhs_n - un - sig * old) * c.inv_dn);
    const double dl = nl - old;
    c.lambda[0] = nl;
    va += (ima * dl) * c.n;
    vb -= (imb * dl) * c.n;
    change = std::abs(dl) * c.dn;
  }
  const double ln = c.lambda[0];

  // Friction rows. u_t1 = t1.(va - vb) - ra wa.t2 - rb wb.t2,
  //                u_t2 = t2.(va - vb) + ra wa.t1 + rb wb.t1.
  {
    const Vec3 dv = va - vb;
    const double ut1 = c.t1.dot(dv) - c.ra * wa.dot(c.t2) - c.rb * wb.dot(c.t2);
    const double ut2 = c.t2.dot(dv) + c.ra * wa.dot(c.t1) + c.rb * wb.dot(c.t1);
    const double o1 = c.lambda[1], o2 = c.lambda[2];
    double l1 = o1 - (ut1 + c.sigma_t * o1) * c.inv_dt;
    double l2 = o2 - (ut2 + c.sigma_t * o2) * c.inv_dt;
    projectDisc(l1, l2, c.mu * ln);
    const double d1 = l1 - o1, d2 = l2 - o2;
    c.lambda[1] = l1;
    c.lambda[2] = l2;
    const Vec3 p = d1 * c.t1 + d2 * c.t2;
    // Angular Jacobians: a: -ra t2 (row 1), +ra t1 (row 2); b: -rb t2, +rb t1.
    const Vec3 ang = d2 * c.t1 - d1 * c.t2;
    va += ima * p;
    wa += (iia * c.ra) * ang;
    vb -= imb * p;
    wb += (iib * c.rb) * ang;
    change = std::max(change, std::max(std::abs(d1), std::abs(d2)) * c.dt);
  }

  // Rolling rows on the relative angular velocity in the tangent plane.
  if (c.rolling_bound > 0.0) {
    const Vec3 dw = wa - wb;
    const double o3 = c.lambda[3], o4 = c.lambda[4];
    double l3 = o3 - (c.t1.dot(dw) + c.sigma_r * o3) * c.inv_dr;
    double l4 = o4 - (c.t2.dot(dw) + c.sigma_r * o4) * c.inv_dr;
    projectDisc(l3, l4, c.rolling_bound * ln);
    const double d3 = l3 - o3, d4 = l4 - o4;
    const Vec3 m = d3 * c.t1 + d4 * c.t2;
    c.lambda[3] = l3;
    c.lambda[4] = l4;
    wa += iia * m;
    wb -= iib * m;
    change = std::max(change, std::max(std::abs(d3), std::abs(d4)) * c.dr);
  }
  // Spin row on the relative angular velocity about the normal.
  if (c.spin_bound > 0.0) {
    const double o5 = c.lambda[5];
    double l5 = o5 - (c.n.dot(wa - wb) + c.sigma_r * o5) * c.inv_dr;
    const double bound = c.spin_bound * ln;
    l5 = std::clamp(l5, -bound, bound);
    const double d5 = l5 - o5;
    c.lambda[5] = l5;
    wa += (iia * d5) * c.n;
    wb -= (iib * d5) * c.n;
    change = std::max(change, std::abs(d5) * c.dr);
  }

  if (ima > 0.0 || iia > 0.0) {
    s.m[c.a].v = va;
    s.m[c.a].w = wa;
  }
  if (c.b_particle && (imb > 0.0 || iib > 0.0)) {
    s.m[c.b].v = vb;
    s.m[c.b].w = wb;
  }
  return change;
}

double solveSphereContact(SphereContact& c, SolverBodies& s) {
  return sphereContactKernel(c, s);
}

void applySphereContactImpulse(const SphereContact& c, SolverBodies& s) {
  const Vec3 p = c.lambda[0] * c.n + c.lambda[1] * c.t1 + c.lambda[2] * c.t2;
  const Vec3 ang = c.lambda[2] * c.t1 - c.lambda[1] * c.t2;
  const Vec3 m = c.lambda[3] * c.t1 + c.lambda[4] * c.t2 + c.lambda[5] * c.n;
  s.m[c.a].v += s.m[c.a].inv_mass * p;
  s.m[c.a].w += s.m[c.a].inv_inertia * (c.ra * ang + m);
  if (c.b_particle) {
    s.m[c.b].v -= s.m[c.b].inv_mass * p;
    s.m[c.b].w += s.m[c.b].inv_inertia * (c.rb * ang - m);
  }
}

double solveBodyContact(BodyContact& c, SolverBodies& s) {
  Vec3& va = s.m[c.a].v;
  Vec3& wa = s.m[c.a].w;
  Vec3& vb = s.m[c.b].v;
  Vec3& wb = s.m[c.b].w;
  const Vec3 lin[3] = {c.n, c.t1, c.t2};
  double change = 0.0;

  auto rowVelocity = [&](int k) {
    double u = c.ang_a[k].dot(wa) - c.ang_b[k].dot(wb);
    if (k < 3) u += lin[k].dot(va - vb);
    return u;
  };
  auto apply = [&](int k, double dl) {
    if (k < 3) {
      va += (c.inv_mass_a * dl) * lin[k];
      vb -= (c.inv_mass_b * dl) * lin[k];
    }
    wa += dl * c.resp_a[k];
    wb -= dl * c.resp_b[k];
  };

  {
    const double sig = c.sigma[0];
    const double old = c.lambda[0];
    const double nl = std::max(0.0, old + (c.rhs_n - rowVelocity(0) - sig * old) * c.inv_d[0]);
    apply(0, nl - old);
    change = std::abs(nl - old) / c.inv_d[0];
    c.lambda[0] = nl;
  }
  const double ln = c.lambda[0];
  {
    const double o1 = c.lambda[1], o2 = c.lambda[2];
    double l1 = o1 - (rowVelocity(1) + c.sigma[1] * o1) * c.inv_d[1];
    double l2 = o2 - (rowVelocity(2) + c.sigma[2] * o2) * c.inv_d[2];
    projectDisc(l1, l2, c.mu * ln);
    apply(1, l1 - o1);
    apply(2, l2 - o2);
    change = std::max({change, std::abs(l1 - o1) / c.inv_d[1], std::abs(l2 - o2) / c.inv_d[2]});
    c.lambda[1] = l1;
    c.lambda[2] = l2;
  }
  if (c.rolling_bound > 0.0) {
    const double bound = c.rolling_bound * ln;
    const double o3 = c.lambda[3], o4 = c.lambda[4];
    double l3 = o3 - (rowVelocity(3) + c.sigma[3] * o3) * c.inv_d[3];
    double l4 = o4 - (rowVelocity(4) + c.sigma[4] * o4) * c.inv_d[4];
    projectDisc(l3, l4, bound);
    apply(3, l3 - o3);
    apply(4, l4 - o4);
    change = std::max({change, std::abs(l3 - o3) / c.inv_d[3], std::abs(l4 - o4) / c.inv_d[4]});
    c.lambda[3] = l3;
    c.lambda[4] = l4;
  }
  if (c.spin_bound > 0.0) {
    const double bound = c.spin_bound * ln;
    const double o5 = c.lambda[5];
    const double l5 = std::clamp(o5 - (rowVelocity(5) + c.sigma[5] * o5) * c.inv_d[5], -bound, bound);
    apply(5, l5 - o5);
    change = std::max(change, std::abs(l5 - o5) / c.inv_d[5]);
    c.lambda[5] = l5;
  }
  return change;
}

void applyBodyContactImpulse(const BodyContact& c, SolverBodies& s) {
  const Vec3 lin[3] = {c.n, c.t1, c.t2};
  for (int k = 0; k < kContactRows; ++k) {
    const double l = c.lambda[k];
    if (l == 0.0) continue;
    if (k < 3) {
      s.m[c.a].v += (c.inv_mass_a * l) * lin[k];
      s.m[c.b].v -= (c.inv_mass_b * l) * lin[k];
    }
    s.m[c.a].w += l * c.resp_a[k];
    s.m[c.b].w -= l * c.resp_b[k];
  }
}

double solveJointRow(JointRow& r, SolverBodies& s) {
  const double old = r.lambda;
  const double nl =
      std::clamp(old + (r.rhs - r.velocity(s) - r.sigma * old) * r.inv_d, r.lo, r.hi);
  r.apply(s, nl - old);
  r.lambda = nl;
  return std::abs(nl - old) / r.inv_d;
}

ActiveSweep beginActiveSweep(SolverProblem& p, const SolverSettings& set, int iteration) {
  ActiveSweep a;
  if (!(set.active_threshold > 0.0) || !p.active_stamp) return a;
  a.stamp = p.active_stamp->data();
  a.sweep = ++p.active_sweep;  // from 1: the stamps start at 0
  a.all = iteration == 0;
  a.threshold = set.active_threshold;
  return a;
}

void markBodyContact(const BodyContact& c, const SolverProblem& p, const ActiveSweep& a, double change) {
  if (!a.stamp || !(change > a.threshold)) return;
  const std::uint32_t np = p.bodies->num_particles;
  if (c.a < np && c.inv_mass_a > 0.0) a.mark(c.a);
  if (c.b < np && c.inv_mass_b > 0.0) a.mark(c.b);
}

double sweepSphereContacts(SolverProblem& p, const SolverSettings& set, const ActiveSweep& a, SolverStats& st) {
  SolverBodies& s = *p.bodies;
  const int threads = set.threads;
  const ActiveSweep* const active = a.stamp ? &a : nullptr;
  double change = 0.0;
  std::uint64_t skipped = 0, total = 0;
  const std::int64_t ncolors = p.numColors();
  if (p.sphere_batches && ncolors > 0) {
    SphereBatch* batches = p.sphere_batches->data();
    const SphereBodyLanes* body_lanes = p.sphere_body_lanes ? p.sphere_body_lanes->data() : nullptr;
    const std::int64_t nparallel = threads > 1 ? std::min<std::int64_t>(p.parallel_colors, ncolors) : 0;
    total = p.batch_begin[ncolors];
    if (nparallel > 0) {
      // Contacts of one colour share no movable particle, so their updates
      // are independent: the result is the same for any thread count and any
      // split. One parallel region per sweep; the threads take chunks of
      // batches in colour order (colour_queue.h). An active sweep reads a
      // stamp only where a colour before it (done, by the queue's
      // acquire-release order) or the batch itself wrote it, so it skips the
      // same batches on any thread count.
      // The calling thread's queue (~10 kB: not on the stack, not made per
      // sweep), shared with the region's threads through the pointer.
      static thread_local ColourQueue own_queue;
      ColourQueue* const queue = &own_queue;
      queue->reset(p.batch_begin.data(), static_cast<int>(nparallel), threads);
#pragma omp parallel num_threads(threads) reduction(max : change) reduction(+ : skipped)
      {
        ColourQueue::Cursor cursor;
        std::int64_t i0 = 0, i1 = 0;
        while (queue->take(cursor, i0, i1)) {
          change = std::max(change, sweepSphereBatches(batches + i0, batches + i1, body_lanes,
                                                       p.sphere_friction_regularization, s, active, &skipped));
          queue->finish(cursor);
        }
      }
    }
    // The small colours (and all of them on one thread), in order.
    change = std::max(change, sweepSphereBatches(batches + p.batch_begin[nparallel], batches + p.batch_begin[ncolors],
                                                 body_lanes, p.sphere_friction_regularization, s, active, &skipped));
  }
  if (p.sphere_contacts) {
    // The serial contacts are always swept; they mark their particles.
    for (auto& c : *p.sphere_contacts) {
      const double ch = sphereContactKernel(c, s);
      change = std::max(change, ch);
      if (active && ch > a.threshold) {
        if (s.m[c.a].inv_mass > 0.0 || s.m[c.a].inv_inertia > 0.0) a.mark(c.a);
        if (c.b_particle && (s.m[c.b].inv_mass > 0.0 || s.m[c.b].inv_inertia > 0.0)) a.mark(c.b);
      }
    }
  }
  st.batches_swept += total - skipped;
  st.batches_skipped += skipped;
  return change;
}

SolverStats PgsSolver::solve(SolverProblem& p, const SolverSettings& set) {
  SolverStats st;
  auto& rows = *p.joint_rows;
  auto& bcs = *p.body_contacts;
  st.joint_rows = static_cast<std::uint32_t>(rows.size());
  st.body_contacts = static_cast<std::uint32_t>(bcs.size());
  st.sphere_contacts = p.numSphereContacts();
  st.colors = p.numColors();
  st.serial_sphere_contacts = p.numSerialSphereContacts();
  for (int it = 0; it < set.max_iterations; ++it) {
    double change = 0.0;
    const ActiveSweep active = beginActiveSweep(p, set, it);
    for (auto& r : rows) change = std::max(change, solveJointRow(r, *p.bodies));
    for (auto& c : bcs) {
      const double ch = solveBodyContact(c, *p.bodies);
      change = std::max(change, ch);
      markBodyContact(c, p, active, ch);
    }
    change = std::max(change, sweepSphereContacts(p, set, active, st));
    st.iterations = it + 1;
    st.residual = change;
    if (change < set.tolerance) break;
  }
  return st;
}

}  // namespace berm_sim
