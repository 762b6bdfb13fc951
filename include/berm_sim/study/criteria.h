// Passing criteria C1/C2 and the wheel-track figures of a run (model.md
// section 7).
//
// Berm frame (as berm.h): the berm runs along y, its cross section lies in
// x-z centred on x = 0, the terrain is z = 0, and the truck comes from x < 0.
// The "horizontal wheel position" is a wheel centre's x in this frame.
//
// Lines (criteriaLines):
//   triangle   C1 = the centreline x = 0,        C2 = the far toe x = W/2;
//   trapezium  C1 = the far crest edge x = B/2,  C2 = the far toe x = W/2.
// C1 can be moved (c1_override). In S1 (tip-head dumping) only C1 applies.
// A criterion is passed when any wheel centre reaches its line at any time.
#pragma once

#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "berm_sim/core/math.h"
#include "berm_sim/study/berm.h"
#include "berm_sim/study/scenario_table.h"

namespace berm_sim {

struct CriteriaLines {
  double c1_x = 0.0;        // [m], berm frame
  double c2_x = 0.0;        // [m]
  bool c2_applies = true;   // false in S1 and the back analysis (ScenarioFacts::c2_applies)
};

/// The lines of `geometry` (a triangle when top_width == 0) for `scenario`.
/// A `c1_override` that is set replaces the C1 line. Throws
/// std::invalid_argument for a bad geometry.
CriteriaLines criteriaLines(const BermGeometry& geometry, Scenario scenario,
                            std::optional<double> c1_override = std::nullopt);

/// One output sample of a wheel: time, centre in the berm frame, and whether
/// its tyre touches a berm particle.
struct WheelSample {
  double t = 0.0;
  Vec3 centre = Vec3::Zero();
  Vec3 velocity = Vec3::Zero();  // recorded, not used by the criteria
  bool berm_contact = false;
};

struct WheelTrack {
  std::string name;                  // e.g. "wheel_rear_left_outer"
  std::vector<WheelSample> samples;  // in time order
};

/// Figures of one wheel.
struct WheelFigures {
  std::string name;
  bool touched = false;         // ever touched the berm
  double first_contact_t = 0.0; // [s], when it first touched
  double max_x_m = 0.0;         // largest horizontal position [m], berm frame
  /// Largest horizontal displacement past the position at first contact [m]
  /// (0 if it never touched).
  double disp_m = 0.0;
  /// Largest rise of the wheel centre above its height at first contact [m].
  double climb_m = 0.0;
};

struct CriteriaResult {
  bool passed_c1 = false;
  bool passed_c2 = false;       // false when C2 does not apply
  bool touched = false;         // any wheel touched the berm
  double max_wheel_x_m = 0.0;   // largest disp_m over the wheels [m]
  double max_wheel_pos_m = 0.0; // largest max_x_m over the wheels: the stopping position [m]
  double max_climb_m = 0.0;     // largest climb_m over the wheels [m]
  std::vector<WheelFigures> wheels;
};

/// Evaluates the tracks. Throws std::invalid_argument when there is no track
/// or a track has no samples or samples out of time order.
CriteriaResult evaluateCriteria(const std::vector<WheelTrack>& tracks, const CriteriaLines& lines);

}  // namespace berm_sim
