// SPOOK stepper coefficients (Lacoursiere 2007, "Ghosts and Machines",
// Umea University, ch. 5; model.md section 1).
//
// A constraint eps * lambda + g + tau * G v = 0 (lambda a force) is
// discretised with step h and d = tau / h into
//
//   (G M^-1 G^T + Sigma) lambda = -a g + Upsilon G v - G v_free,
//   a = 4 / (h (1 + 4 d)),  Upsilon = 1 / (1 + 4 d),
//   Sigma = 4 eps / (h^2 (1 + 4 d)),
//
// where lambda is now an impulse, v the velocity at the start of the step and
// v_free = v + h M^-1 f_ext. For small h this tends to the impulse of the
// spring-damper, lambda = -h (g / eps + (tau / eps) G v) (checked in
// test_spook.cpp). The coefficients depend on h: they are recomputed every
// time a row is built, never cached across steps.
#pragma once

namespace berm_sim {

struct SpookCoefficients {
  double a = 0.0;        // multiplies the violation g [1/s]
  double upsilon = 0.0;  // multiplies G v [-]
  double sigma = 0.0;    // regularisation added to the diagonal [1/kg]

  /// compliance eps [m/N] (= 1/stiffness), damping time tau [s], step h [s].
  static SpookCoefficients make(double compliance, double damping_time, double h) {
    const double d = damping_time / h;
    const double denom = 1.0 + 4.0 * d;
    return SpookCoefficients{4.0 / (h * denom), 1.0 / denom, 4.0 * compliance / (h * h * denom)};
  }
};

}  // namespace berm_sim

#include <algorithm>
#include <cmath>

namespace berm_sim {

/// Largest NDEM time step of model.md section 1 (Servin et al. 2014):
/// h < eps_tol d_min / v_n (a contact must not close by more than eps_tol of
/// the smallest diameter in one step) and h < sqrt(2 eps_tol d_min / g) (nor
/// under gravity alone). d_min [m], v_n characteristic normal contact
/// velocity [m/s], eps_tol typically 0.01-0.05.
inline double ndemMaxTimeStep(double d_min, double v_n, double eps_tol = 0.02, double g = 9.81) {
  const double by_speed = v_n > 0.0 ? eps_tol * d_min / v_n : 1e300;
  return std::min(by_speed, std::sqrt(2.0 * eps_tol * d_min / g));
}

}  // namespace berm_sim
