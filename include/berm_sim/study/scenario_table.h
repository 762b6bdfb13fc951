// The scenarios of the study (model.md section 6, Table 9) and the back
// analysis of the full-scale test (section 3) as one type, with one table of
// what sets each apart: code asks the table, not the scenario's name.
//
//   S1  reversing: tip-head dumping, the truck backs into the berm (C1 only)
//   S2  head-on: driving forward, square to the berm
//   S3  shallow angle: forward at beta 10 or 30 deg to the berm's axis
//   S4  skidding: parallel to the berm, sliding sideways into it
//   back-analysis: the full-scale test, reversing as S1
#pragma once

#include <string>

namespace berm_sim {

enum class Scenario { S1, S2, S3, S4, BackAnalysis };

/// How the truck meets the berm (scenario.h, initial state, step 3).
enum class Approach {
  Reversing,  // heading -travel: the rear tyres meet the berm
  Forward,    // heading = travel
  Skidding,   // heading +y (along the berm), sliding toward it at the skid ratio
};

struct ScenarioFacts {
  Scenario id;
  const char* name;   // on the command line, in result.json and in file names
  const char* title;  // in frame captions
  Approach approach;
  double default_angle_deg;  // beta when none is given
  double default_length_m;   // the berm's length when none is given (Table 9: 60 m for the oblique S3, S4)
  bool c2_applies;           // criterion C2 (the far toe); tip-head dumping has C1 only
  bool in_study;             // one of Table 9's S1-S4: what a sweep and the ROS node run
  /// A sweep's defaults (Table 9): the speed range, all three berms (tri,
  /// tra1, tra2) or the triangle alone, and whether the approach angle is
  /// swept (SweepSpec::s3_angles) and then names the configuration.
  double sweep_speed_min_kmh, sweep_speed_max_kmh;
  bool sweep_all_berms;
  bool sweeps_angle;
};

inline constexpr ScenarioFacts kScenarioTable[] = {
    {Scenario::S1, "S1", "S1 reversing", Approach::Reversing, 90.0, 30.0, false, true, 5.0, 30.0, false, false},
    {Scenario::S2, "S2", "S2 head-on", Approach::Forward, 90.0, 30.0, true, true, 10.0, 70.0, true, false},
    {Scenario::S3, "S3", "S3 shallow angle", Approach::Forward, 30.0, 60.0, true, true, 10.0, 70.0, true, true},
    {Scenario::S4, "S4", "S4 skidding", Approach::Skidding, 0.0, 60.0, true, true, 10.0, 70.0, true, false},
    // Not swept: no sweep defaults.
    {Scenario::BackAnalysis, "back-analysis", "back analysis", Approach::Reversing, 90.0, 30.0, false, false, 0.0,
     0.0, false, false},
};

/// The scenario's row of kScenarioTable.
const ScenarioFacts& scenarioFacts(Scenario s);
/// "S1" ... "S4", "back-analysis".
const char* scenarioName(Scenario s);

/// The scenario of a name, exactly as scenarioName writes it. Throws
/// std::invalid_argument "unknown scenario 'x' (S1, S2, S3, S4 or
/// back-analysis)"; with study_only, the back analysis is unknown too and
/// the message names S1-S4 only.
Scenario parseScenario(const std::string& name, bool study_only = false);
/// Whether parseScenario(name, study_only) would succeed.
bool isScenarioName(const std::string& name, bool study_only = false);
/// "S1, S2, S3, S4 or back-analysis" (study_only: "S1, S2, S3 or S4"), for
/// messages.
std::string scenarioNames(bool study_only = false);

}  // namespace berm_sim
