// Passing criteria on synthetic wheel tracks and the critical-velocity
// interpolation on synthetic stopping curves (issue #5; model.md section 7).
#include <gtest/gtest.h>

#include <cmath>

#include "berm_sim/study/criteria.h"
#include "berm_sim/study/critical_velocity.h"

namespace berm_sim {
namespace {

/// A wheel that rolls from x0 at constant speed, touches the berm at
/// x_touch, climbs linearly to `climb` and stops at x_stop.
WheelTrack track(const char* name, double x0, double x_touch, double x_stop, double climb, double z0 = 2.0) {
  WheelTrack t;
  t.name = name;
  const double v = 2.0;  // m/s
  for (double time = 0.0;; time += 0.01) {
    WheelSample s;
    s.t = time;
    const double x = std::min(x_stop, x0 + v * time);
    const double frac = x_stop > x_touch ? std::max(0.0, (x - x_touch) / (x_stop - x_touch)) : 0.0;
    s.centre = Vec3(x, 5.0, z0 + climb * frac);
    s.berm_contact = x >= x_touch;
    t.samples.push_back(s);
    if (x >= x_stop) break;
  }
  return t;
}

TEST(Criteria, LinesPerGeometryAndScenario) {
  // Triangle: C1 the centreline, C2 the far toe (W / 2 = H / tan 40 deg).
  const BermGeometry tri = bermGeometry("Tri", 2, 30);
  CriteriaLines l = criteriaLines(tri, Scenario::S2);
  EXPECT_EQ(l.c1_x, 0.0);
  EXPECT_NEAR(l.c2_x, 2.0 / std::tan(40.0 * M_PI / 180.0), 1e-12);
  EXPECT_TRUE(l.c2_applies);
  // Trapezium: C1 the far edge of the crest flat.
  for (const char* type : {"Tra1", "Tra2"}) {
    const BermGeometry g = bermGeometry(type, 3, 30);
    l = criteriaLines(g, Scenario::S3);
    EXPECT_DOUBLE_EQ(l.c1_x, 0.5 * g.top_width) << type;
    EXPECT_DOUBLE_EQ(l.c2_x, 0.5 * g.baseWidth()) << type;
  }
  // S1: only C1.
  EXPECT_FALSE(criteriaLines(tri, Scenario::S1).c2_applies);
  // The back analysis reverses as S1 does: only C1.
  EXPECT_FALSE(criteriaLines(tri, Scenario::BackAnalysis).c2_applies);
  // A configurable C1 line.
  EXPECT_EQ(criteriaLines(bermGeometry("Tra2", 4, 60), Scenario::S4, -0.5).c1_x, -0.5);
}

TEST(Criteria, WheelTracksAgainstEachLine) {
  const BermGeometry tri = bermGeometry("Tri", 2, 30);  // C1 0, C2 2.383
  const CriteriaLines lines = criteriaLines(tri, Scenario::S2);
  const double toe = -0.5 * tri.baseWidth();
  // Stops before the centreline: neither criterion.
  CriteriaResult r = evaluateCriteria({track("a", -10, toe, -0.3, 0.5), track("b", -12, toe, -2.0, 0.2)}, lines);
  EXPECT_FALSE(r.passed_c1);
  EXPECT_FALSE(r.passed_c2);
  EXPECT_TRUE(r.touched);
  EXPECT_NEAR(r.max_wheel_pos_m, -0.3, 1e-12);
  EXPECT_NEAR(r.max_wheel_x_m, -0.3 - toe, 0.02 + 1e-12);  // past first contact, one sample of slack
  EXPECT_NEAR(r.max_climb_m, 0.5, 0.01);
  ASSERT_EQ(r.wheels.size(), 2u);
  EXPECT_NEAR(r.wheels[1].climb_m, 0.2, 0.01);
  // One wheel past the centreline but short of the toe: C1 only.
  r = evaluateCriteria({track("a", -10, toe, 0.4, 1.0), track("b", -12, toe, -2.0, 0.2)}, lines);
  EXPECT_TRUE(r.passed_c1);
  EXPECT_FALSE(r.passed_c2);
  // Over the berm: both.
  r = evaluateCriteria({track("a", -10, toe, 3.0, 1.5)}, lines);
  EXPECT_TRUE(r.passed_c1);
  EXPECT_TRUE(r.passed_c2);
  // S1 never reports C2.
  r = evaluateCriteria({track("a", -10, toe, 3.0, 1.5)}, criteriaLines(tri, Scenario::S1));
  EXPECT_TRUE(r.passed_c1);
  EXPECT_FALSE(r.passed_c2);
  // Trapezium Tra1 H 3: C1 at +0.5 m. A wheel at +0.3 m has crossed the
  // centreline but not C1.
  const BermGeometry tra = bermGeometry("Tra1", 3, 30);
  r = evaluateCriteria({track("a", -10, -0.5 * tra.baseWidth(), 0.3, 1.0)}, criteriaLines(tra, Scenario::S2));
  EXPECT_FALSE(r.passed_c1);
  r = evaluateCriteria({track("a", -10, -0.5 * tra.baseWidth(), 0.6, 1.0)}, criteriaLines(tra, Scenario::S2));
  EXPECT_TRUE(r.passed_c1);
  EXPECT_FALSE(r.passed_c2);
  // A wheel that never touches: no displacement or climb is counted.
  r = evaluateCriteria({track("a", -20, 100, -15, 0.0)}, lines);
  EXPECT_FALSE(r.touched);
  EXPECT_EQ(r.max_wheel_x_m, 0.0);
  EXPECT_EQ(r.max_climb_m, 0.0);
}

TEST(Criteria, RejectsBadTracks) {
  const CriteriaLines lines = criteriaLines(bermGeometry("Tri", 2, 30), Scenario::S2);
  EXPECT_THROW(evaluateCriteria({}, lines), std::invalid_argument);
  WheelTrack empty;
  empty.name = "empty";
  EXPECT_THROW(evaluateCriteria({empty}, lines), std::invalid_argument);
  WheelTrack back = track("back", -10, -2, -1, 0.1);
  std::swap(back.samples[0], back.samples[5]);
  EXPECT_THROW(evaluateCriteria({back}, lines), std::invalid_argument);
}

TEST(CriticalVelocity, InterpolatesBetweenTheBracketingSpeeds) {
  // Stopping position linear in speed: x = -3 + 0.1 v, so C1 (x = 0) is
  // reached at exactly 30 km/h, whatever the sampling.
  std::vector<SpeedRun> runs;
  for (double v = 10; v <= 70; v += 5) runs.push_back({v, -3.0 + 0.1 * v});
  CriticalVelocity c = criticalVelocity(runs, 0.0);
  EXPECT_EQ(c.kind, CriticalVelocity::Kind::Interpolated);
  EXPECT_NEAR(c.kmh, 30.0, 1e-12);
  // A line between samples: x = 0.12 at v = 31.2 km/h, bracket 30-35.
  c = criticalVelocity(runs, 0.12);
  EXPECT_NEAR(c.kmh, 31.2, 1e-12);
  EXPECT_EQ(c.lo_kmh, 30.0);
  EXPECT_EQ(c.hi_kmh, 35.0);
  EXPECT_EQ(c.kindName(), "interpolated");
  // The stopping point far from the line on the passing side (the truck
  // went over): still linear between the bracketing speeds.
  runs = {{40, 3.9}, {10, -2.0}, {20, -1.0}, {30, -0.5}};  // unsorted on purpose
  c = criticalVelocity(runs, 2.383);
  EXPECT_NEAR(c.kmh, 30.0 + (2.383 + 0.5) * 10.0 / 4.4, 1e-12);
  // The first crossing counts, not a later run that stops short again.
  runs = {{10, -1.0}, {15, 0.5}, {20, -0.2}, {25, 1.0}};
  EXPECT_NEAR(criticalVelocity(runs, 0.0).kmh, 10.0 + 1.0 * 5.0 / 1.5, 1e-12);
}

TEST(CriticalVelocity, OutsideTheModelledRange) {
  std::vector<SpeedRun> runs = {{10, -2.0}, {15, -1.5}, {20, -1.0}};
  CriticalVelocity c = criticalVelocity(runs, 0.0);
  EXPECT_EQ(c.kind, CriticalVelocity::Kind::AboveRange);
  EXPECT_EQ(c.kmh, 20.0);
  EXPECT_EQ(c.kindName(), "above_range");
  c = criticalVelocity(runs, -3.0);
  EXPECT_EQ(c.kind, CriticalVelocity::Kind::BelowRange);
  EXPECT_EQ(c.kmh, 10.0);
  EXPECT_THROW(criticalVelocity({}, 0.0), std::invalid_argument);
  EXPECT_THROW(criticalVelocity({{10, 0.0}, {10, 1.0}}, 0.5), std::invalid_argument);
  EXPECT_THROW(criticalVelocity({{10, NAN}}, 0.5), std::invalid_argument);
}

TEST(CriticalVelocity, SpreadOverSeeds) {
  auto cv = [](CriticalVelocity::Kind kind, double kmh) {
    CriticalVelocity c;
    c.kind = kind;
    c.kmh = kmh;
    return c;
  };
  using K = CriticalVelocity::Kind;
  // Every seed bracketed: the plain mean.
  SeedSpread s = seedSpread({cv(K::Interpolated, 21.5), cv(K::Interpolated, 24.0), cv(K::Interpolated, 27.1)});
  EXPECT_EQ(s.seeds, 3u);
  EXPECT_EQ(s.interpolated, 3u);
  EXPECT_NEAR(s.mean_kmh, (21.5 + 24.0 + 27.1) / 3.0, 1e-12);
  EXPECT_EQ(s.min_kmh, 21.5);
  EXPECT_EQ(s.max_kmh, 27.1);
  EXPECT_EQ(s.meanKind(), "interpolated");
  // A seed that never passed counts at its highest speed: the mean is a lower
  // bound (conservative), and says so.
  s = seedSpread({cv(K::Interpolated, 20.0), cv(K::AboveRange, 50.0), cv(K::Interpolated, 26.0)});
  EXPECT_NEAR(s.mean_kmh, 32.0, 1e-12);
  EXPECT_EQ(s.min_kmh, 20.0);
  EXPECT_EQ(s.max_kmh, 50.0);
  EXPECT_EQ(s.interpolated, 2u);
  EXPECT_EQ(s.above, 1u);
  EXPECT_EQ(s.below, 0u);
  EXPECT_EQ(s.meanKind(), "lower_bound");
  // One that passed at the lowest speed: an upper bound; both: neither.
  s = seedSpread({cv(K::BelowRange, 5.0), cv(K::Interpolated, 10.0)});
  EXPECT_NEAR(s.mean_kmh, 7.5, 1e-12);
  EXPECT_EQ(s.meanKind(), "upper_bound");
  EXPECT_EQ(seedSpread({cv(K::BelowRange, 5.0), cv(K::AboveRange, 30.0)}).meanKind(), "unknown");
  // One seed: its own value.
  s = seedSpread({cv(K::Interpolated, 33.3)});
  EXPECT_EQ(s.mean_kmh, 33.3);
  EXPECT_EQ(s.min_kmh, 33.3);
  EXPECT_EQ(s.max_kmh, 33.3);
  EXPECT_THROW(seedSpread({}), std::invalid_argument);
}

}  // namespace
}  // namespace berm_sim
