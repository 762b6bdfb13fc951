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
