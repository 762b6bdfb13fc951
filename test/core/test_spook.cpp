// SPOOK coefficients (Lacoursiere 2007) against their continuous limits.
#include <gtest/gtest.h>

#include <cmath>

#include "berm_sim/core/spook.h"

using berm_sim::SpookCoefficients;

// For h -> 0 the SPOOK impulse tends to -h (k g + c G v); with one mass on a
// spring the discrete rhs / (1/m + Sigma) must approach that within O(h).
TEST(Spook, TendsToSpringDamperImpulse) {
  const double k = 1e6, c = 2e3, m = 10.0, g = 1e-3, gv = 0.2;
  for (double h : {1e-4, 1e-5, 1e-6}) {
    const auto s = SpookCoefficients::make(1.0 / k, c / k, h);
    // rhs with v_free = v (no external force): -a g + Upsilon Gv - Gv
    const double lambda = (-s.a * g + s.upsilon * gv - gv) / (1.0 / m + s.sigma);
    const double expected = -h * (k * g + c * gv);
    // Leading error: the mass term 1/m against Sigma ~ 1/(c h).
    EXPECT_NEAR(lambda / expected, 1.0, 3.0 * c * h / m) << "h = " << h;
  }
}

TEST(Spook, IdealConstraintLimits) {
  // eps = 0, d = 0: a = 4/h, Upsilon = 1, Sigma = 0 (undamped stiff limit).
  const auto s = SpookCoefficients::make(0.0, 0.0, 0.01);
  EXPECT_DOUBLE_EQ(s.a, 400.0);
  EXPECT_DOUBLE_EQ(s.upsilon, 1.0);
  EXPECT_DOUBLE_EQ(s.sigma, 0.0);
  // d = 2 (tau = 2h): a = 4/(9h), Upsilon = 1/9.
  const auto t = SpookCoefficients::make(0.0, 0.02, 0.01);
  EXPECT_NEAR(t.a, 4.0 / 0.09, 1e-9);
  EXPECT_NEAR(t.upsilon, 1.0 / 9.0, 1e-12);
}

TEST(Spook, NdemTimeStepLimits) {
  // d_min = 0.06 m, eps_tol = 0.02: 1.2e-3 s at 1 m/s; gravity bound
  // sqrt(2 * 0.02 * 0.06 / 9.81) = 0.01564 s governs slow contacts.
  EXPECT_NEAR(berm_sim::ndemMaxTimeStep(0.06, 1.0), 1.2e-3, 1e-12);
  EXPECT_NEAR(berm_sim::ndemMaxTimeStep(0.06, 0.01), std::sqrt(2 * 0.02 * 0.06 / 9.81), 1e-12);
}
