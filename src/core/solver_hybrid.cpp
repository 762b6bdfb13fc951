// Hybrid direct + iterative solver.
//
// The equality rows of the joints (the articulated multibody system, where
// mass ratios of 1000:1 and long chains stall PGS) form one block that is
// solved exactly in every Gauss-Seidel sweep with a dense LDL^T
// factorisation of its Schur complement A = G M^-1 G^T + Sigma, built once
// per step. Contacts, friction and bounded joint rows (motors, limits) are
// relaxed by PGS around it. This is the block Gauss-Seidel "split" of
// Lindmark & Servin 2018 (Robotics and Autonomous Systems 106) and AGX
// Dynamics: each sweep is exact for the joints given the current contact
// impulses.
#include <algorithm>
#include <chrono>
#include <cmath>

#include "berm_sim/core/solver.h"

namespace berm_sim {
namespace {

/// J_i M^-1 J_j^T for two joint rows (entities that are not shared add 0).
double coupling(const JointRow& ri, const JointRow& rj) {
  double sum = 0.0;
  if (ri.a == rj.a) sum += ri.la.dot(rj.ma_l) + ri.aa.dot(rj.ma_a);
  if (ri.a == rj.b) sum += ri.la.dot(rj.mb_l) + ri.aa.dot(rj.mb_a);
  if (ri.b == rj.a) sum += ri.lb.dot(rj.ma_l) + ri.ab.dot(rj.ma_a);
  if (ri.b == rj.b) sum += ri.lb.dot(rj.mb_l) + ri.ab.dot(rj.mb_a);
  if (ri.n_extra == 0 && rj.n_extra == 0) return sum;
  // Multi-body coupling rows: the angular terms beyond a and b.
  for (int k = 0; k < ri.n_extra; ++k) {
    const std::uint32_t e = ri.extra[k];
    const Vec3& jac = ri.extra_ang[k];
    if (e == rj.a) sum += jac.dot(rj.ma_a);
    if (e == rj.b) sum += jac.dot(rj.mb_a);
    for (int m = 0; m < rj.n_extra; ++m) {
      if (e == rj.extra[m]) sum += jac.dot(rj.extra_m_ang[m]);
    }
  }
  for (int m = 0; m < rj.n_extra; ++m) {
    const std::uint32_t e = rj.extra[m];
    if (e == ri.a) sum += ri.aa.dot(rj.extra_m_ang[m]);
    if (e == ri.b) sum += ri.ab.dot(rj.extra_m_ang[m]);
  }
  return sum;
}

}  // namespace

SolverStats HybridSolver::solve(SolverProblem& p, const SolverSettings& set) {
  SolverStats st;
  auto& rows = *p.joint_rows;
  auto& bcs = *p.body_contacts;
  SolverBodies& s = *p.bodies;
  const int n = static_cast<int>(p.num_equality_rows);
  st.joint_rows = static_cast<std::uint32_t>(rows.size());
  st.body_contacts = static_cast<std::uint32_t>(bcs.size());
  st.sphere_contacts = p.numSphereContacts();
  st.colors = p.numColors();
  st.serial_sphere_contacts = p.numSerialSphereContacts();

  using Clock = std::chrono::steady_clock;
  auto since = [](Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); };
  if (n > 0) {
    const auto t0 = Clock::now();
    matrix_.resize(n, n);
    for (int i = 0; i < n; ++i) {
      for (int j = i; j < n; ++j) {
        const double a = coupling(rows[i], rows[j]);
        matrix_(i, j) = a;
        matrix_(j, i) = a;
      }
      matrix_(i, i) += rows[i].sigma;
    }
    factor_.compute(matrix_);
    residual_.resize(n);
    delta_.resize(n);
    st.wall_direct_s += since(t0);
  }

  const bool only_joints = bcs.empty() && st.sphere_contacts == 0 &&
                           rows.size() == static_cast<std::size_t>(n);
  for (int it = 0; it < set.max_iterations; ++it) {
    double change = 0.0;
    if (n > 0) {
      const auto t0 = Clock::now();
      for (int i = 0; i < n; ++i) {
        residual_[i] = rows[i].rhs - rows[i].velocity(s) - rows[i].sigma * rows[i].lambda;
      }
      change = residual_.lpNorm<Eigen::Infinity>();
      delta_ = factor_.solve(residual_);
      for (int i = 0; i < n; ++i) {
        rows[i].lambda += delta_[i];
        rows[i].apply(s, delta_[i]);
      }
      st.wall_direct_s += since(t0);
    }
    const ActiveSweep active = beginActiveSweep(p, set, it);
    for (std::size_t i = n; i < rows.size(); ++i) change = std::max(change, solveJointRow(rows[i], s));
    for (auto& c : bcs) {
      const double ch = solveBodyContact(c, s);
      change = std::max(change, ch);
      markBodyContact(c, p, active, ch);
    }
    change = std::max(change, sweepSphereContacts(p, set, active, st));
    st.iterations = it + 1;
    st.residual = change;
    // A pure joint system is solved exactly by one sweep; the second one
    // measures the residual left by round-off.
    if (change < set.tolerance || (only_joints && it >= 1)) break;
  }
  return st;
}

}  // namespace berm_sim
