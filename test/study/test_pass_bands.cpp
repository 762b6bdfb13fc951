// The validations' pass bands (pass_bands.h): the figures docs/cli.md states,
// and the checks' edges, which are inside the band.
#include <gtest/gtest.h>

#include <cmath>

#include "berm_sim/study/berm.h"
#include "berm_sim/study/pass_bands.h"
#include "berm_sim/study/scenario.h"
#include "berm_sim/study/tilt_box.h"
#include "berm_sim/study/truck_validation.h"

using namespace berm_sim;

TEST(PassBands, AreTheDocumentedFigures) {
  using namespace pass_bands;
  EXPECT_EQ(kRollingResistancePct.lo, 0.4);
  EXPECT_EQ(kRollingResistancePct.hi, 0.6);
  EXPECT_EQ(kBatterDeg.lo, 35.0);
  EXPECT_EQ(kBatterDeg.hi, 39.0);
  EXPECT_EQ(kTiltDeg.lo, 39.0);
  EXPECT_EQ(kTiltDeg.hi, 43.0);
  EXPECT_EQ(kClimbM.lo, 0.50);
  EXPECT_EQ(kClimbM.hi, 0.75);
  EXPECT_EQ(kDispM.lo, 1.45);
  EXPECT_EQ(kDispM.hi, 2.10);
  EXPECT_EQ(kAxleLoadTolerance, 0.05);
  EXPECT_EQ(kFrontShareTolerancePts, 2.0);
  EXPECT_EQ(kBounceFrequencyTolerance, 0.10);
}

TEST(PassBands, ChecksTheFigures) {
  EXPECT_TRUE(coastDownPasses(0.4, 0.99));
  EXPECT_TRUE(coastDownPasses(0.6, 0.99));
  EXPECT_FALSE(coastDownPasses(0.61, 0.99));
  EXPECT_FALSE(coastDownPasses(0.5, 0.98));  // R^2 must exceed 0.98
  EXPECT_FALSE(coastDownPasses(NAN, 0.99));
  EXPECT_TRUE(axleLoadPasses(-0.05));
  EXPECT_FALSE(axleLoadPasses(0.051));
  EXPECT_TRUE(frontSharePasses(35.0, 33.0));
  EXPECT_FALSE(frontSharePasses(35.1, 33.0));
  EXPECT_TRUE(bounceFrequencyPasses(1.09));
  EXPECT_FALSE(bounceFrequencyPasses(0.89));
  EXPECT_TRUE(jointErrorsPass(1e-4, 2e-4, 1e-4, 1e-4));
  EXPECT_FALSE(jointErrorsPass(1e-4, 3e-4, 1e-4, 1e-4));  // growing
  EXPECT_FALSE(jointErrorsPass(1e-3, 1e-3, 0, 0));         // not below 1e-3
  EXPECT_TRUE(batterPasses(35.0, 39.0));
  EXPECT_FALSE(batterPasses(37.0, 39.5));
  EXPECT_TRUE(isTiltBoxCalibration(0.5, 0.2));
  EXPECT_FALSE(isTiltBoxCalibration(0.3, 0.2));
  EXPECT_FALSE(tiltPasses(false, 41.0));  // never slid
  EXPECT_TRUE(tiltPasses(true, 43.0));
  EXPECT_TRUE(backAnalysisSidePasses(0.57, 2.03));  // the measured right side
  EXPECT_TRUE(backAnalysisSidePasses(0.70, 1.64));  // and the left
  EXPECT_FALSE(backAnalysisSidePasses(0.45, 1.6));
}

TEST(PassBands, ResultsKnowTheirBands) {
  AxleLoads a;
  a.table_front_kN = 2123.0;
  a.table_rear_kN = 4056.0;
  a.front_kN = 2123.0 * 1.04;
  a.rear_kN = 4056.0 * 0.98;
  a.front_pct = 100.0 * a.front_kN / (a.front_kN + a.rear_kN);
  EXPECT_TRUE(passes(a));
  a.rear_kN = 4056.0 * 0.94;
  EXPECT_FALSE(passes(a));

  CoastDownResult c;
  c.rolling_resistance_pct = 0.5;
  c.r2 = 0.999;
  EXPECT_TRUE(passes(c));

  StraightLineResult s;
  s.distance_m = 100.0;
  s.max_heading_change_deg = 0.2;
  EXPECT_TRUE(passes(s, 100.0));
  EXPECT_FALSE(passes(s, 100.5));  // stopped short

  BermReport b;
  b.batter_deg_left = 36.0;
  b.batter_deg_right = 38.0;
  EXPECT_TRUE(passes(b));

  TiltBoxResult t;
  t.slid = true;
  t.tilt_deg = 41.0;
  EXPECT_EQ(passes(t, 0.5, 0.2), std::optional<bool>(true));
  EXPECT_EQ(passes(t, 0.3, 0.1), std::nullopt);  // a parameter study point

  SideFigures f;
  f.climb_m = 0.6;
  f.disp_m = 1.8;
  EXPECT_TRUE(passes(f));
}
