// The scenario type (scenario_table.h): names both ways, the errors naming
// the valid names, and the facts that used to be string comparisons.
#include <gtest/gtest.h>

#include <set>
#include <stdexcept>
#include <string>

#include "berm_sim/study/scenario_table.h"

using namespace berm_sim;

namespace {

std::string parseError(const std::string& name, bool study_only) {
  try {
    parseScenario(name, study_only);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(accepted)";
}

}  // namespace

TEST(ScenarioTable, NamesRoundTrip) {
  std::set<Scenario> seen;
  for (const ScenarioFacts& f : kScenarioTable) {
    EXPECT_TRUE(seen.insert(f.id).second) << f.name << " twice in the table";
    EXPECT_EQ(parseScenario(f.name), f.id);
    EXPECT_STREQ(scenarioName(f.id), f.name);
    EXPECT_EQ(&scenarioFacts(f.id), &f);
  }
  EXPECT_EQ(seen.size(), 5u);
  EXPECT_EQ(scenarioNames(), "S1, S2, S3, S4 or back-analysis");
  EXPECT_EQ(scenarioNames(true), "S1, S2, S3 or S4");
}

TEST(ScenarioTable, ParsesExactNamesOnly) {
  for (const char* bad : {"S5", "s2", "Z2", "2", " S2", "S2 ", "", "back analysis"}) {
    EXPECT_FALSE(isScenarioName(bad)) << bad;
    EXPECT_EQ(parseError(bad, false), "unknown scenario '" + std::string(bad) + "' (S1, S2, S3, S4 or back-analysis)");
  }
  // The study's S1-S4 (sweeps, the ROS node): the back analysis is not one.
  EXPECT_TRUE(isScenarioName("back-analysis"));
  EXPECT_FALSE(isScenarioName("back-analysis", true));
  EXPECT_EQ(parseError("back-analysis", true), "unknown scenario 'back-analysis' (S1, S2, S3 or S4)");
  EXPECT_EQ(parseScenario("S4", true), Scenario::S4);
}

// Table 9 and section 3 of model.md: what each scenario's runs and sweeps
// did by comparing names before the table existed.
TEST(ScenarioTable, Facts) {
  const ScenarioFacts& s1 = scenarioFacts(Scenario::S1);
  const ScenarioFacts& s2 = scenarioFacts(Scenario::S2);
  const ScenarioFacts& s3 = scenarioFacts(Scenario::S3);
  const ScenarioFacts& s4 = scenarioFacts(Scenario::S4);
  const ScenarioFacts& ba = scenarioFacts(Scenario::BackAnalysis);
  EXPECT_EQ(s1.approach, Approach::Reversing);
  EXPECT_EQ(s2.approach, Approach::Forward);
  EXPECT_EQ(s3.approach, Approach::Forward);
  EXPECT_EQ(s4.approach, Approach::Skidding);
  EXPECT_EQ(ba.approach, Approach::Reversing);
  EXPECT_EQ(s1.default_angle_deg, 90.0);
  EXPECT_EQ(s2.default_angle_deg, 90.0);
  EXPECT_EQ(s3.default_angle_deg, 30.0);
  EXPECT_EQ(s4.default_angle_deg, 0.0);
  EXPECT_EQ(ba.default_angle_deg, 90.0);
  // The 30/60 m rule: the oblique approaches need the longer berm.
  EXPECT_EQ(s1.default_length_m, 30.0);
  EXPECT_EQ(s2.default_length_m, 30.0);
  EXPECT_EQ(s3.default_length_m, 60.0);
  EXPECT_EQ(s4.default_length_m, 60.0);
  EXPECT_EQ(ba.default_length_m, 30.0);
  // Tip-head dumping (and the back analysis, a reversing truck) has C1 only.
  EXPECT_FALSE(s1.c2_applies);
  EXPECT_TRUE(s2.c2_applies && s3.c2_applies && s4.c2_applies);
  EXPECT_FALSE(ba.c2_applies);
  EXPECT_TRUE(s1.in_study && s2.in_study && s3.in_study && s4.in_study);
  EXPECT_FALSE(ba.in_study);
  // The sweep's defaults: S1 5-30 km/h on the triangle only, the others
  // 10-70 km/h on all three berms; only S3 sweeps (and is named by) its angle.
  EXPECT_EQ(s1.sweep_speed_min_kmh, 5.0);
  EXPECT_EQ(s1.sweep_speed_max_kmh, 30.0);
  EXPECT_FALSE(s1.sweep_all_berms);
  for (const ScenarioFacts* f : {&s2, &s3, &s4}) {
    EXPECT_EQ(f->sweep_speed_min_kmh, 10.0) << f->name;
    EXPECT_EQ(f->sweep_speed_max_kmh, 70.0) << f->name;
    EXPECT_TRUE(f->sweep_all_berms) << f->name;
    EXPECT_EQ(f->sweeps_angle, f == &s3) << f->name;
  }
}
