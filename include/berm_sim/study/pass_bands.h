// The pass bands of the validations (`berm_sim validate`, its report and the
// tests use these, and only these): each target and tolerance stated once.
// The sources of the targets are in model.md sections 3-5 and fidelity.md.
#pragma once

#include <optional>

namespace berm_sim {

struct AxleLoads;
struct CoastDownResult;
struct BounceResult;
struct StraightLineResult;
struct BermReport;
struct TiltBoxResult;
struct SideFigures;

/// A closed interval [lo, hi] a figure must fall in.
struct PassBand {
  double lo, hi;
  constexpr bool contains(double v) const { return v >= lo && v <= hi; }
};

namespace pass_bands {

// truck-static: each axle load within 5 % of model.md Table 5, the front
// axle's share of the total within 2 percentage points of the table's.
constexpr double kAxleLoadTolerance = 0.05;    // relative
constexpr double kFrontShareTolerancePts = 2.0;  // percentage points

// coast-down: the study's model decelerates with an effective rolling
// resistance of about 0.5 % of the weight (model.md section 3);
// config/truck.yaml's tyre rolling resistance is calibrated to it, so the
// band is 0.4-0.6 % with a linear decay (R^2 above 0.98).
constexpr PassBand kRollingResistancePct{0.4, 0.6};
constexpr double kCoastDownMinR2 = 0.98;  // exclusive

// suspension-drop: the bounce frequency within 10 % of the heave-pitch
// model's heave mode.
constexpr double kBounceFrequencyTolerance = 0.10;  // relative

// straight-line: at 60 km/h over 100 m the heading holds within 0.5 deg and
// the ideal joint rows' violations stay below 1e-3 m and 1e-3 rad, the last
// second's at most twice the first's (plus 1e-6: not growing).
constexpr double kMaxHeadingChangeDeg = 0.5;
constexpr double kMaxJointErrorM = 1e-3, kMaxJointErrorRad = 1e-3;  // exclusive
constexpr double kJointErrorGrowth = 2.0, kJointErrorSlack = 1e-6;

// berm-relax: both relaxed batter angles within 35-39 deg, the study's ~37
// deg (not checked for the back analysis' trapezium, whose batter is its
// mould's).
constexpr PassBand kBatterDeg{35.0, 39.0};

// tilt-box: with the calibrated friction pair (mu_s 0.5, mu_r 0.2) on the
// full rig (0.72 m inside) the upper compartment slides off at 39-43 deg
// (measured). Another friction pair is a parameter study point, not a check.
constexpr PassBand kTiltDeg{39.0, 43.0};
constexpr double kTiltBoxMuS = 0.5, kTiltBoxMuR = 0.2, kTiltBoxRigInsideM = 0.72;

// back-analysis (issue #9): on each side a climb within 0.50-0.75 m and a
// displacement within 1.45-2.10 m, the study's model (0.54 m, 1.6 m) within
// 10 %, widened to the measured scatter (climb 0.57 / 0.70 m, displacement
// 1.64 / 2.03 m; model.md section 3). No band is published: this one is ours.
constexpr PassBand kClimbM{0.50, 0.75};
constexpr PassBand kDispM{1.45, 2.10};

}  // namespace pass_bands

// Checks on the figures (as a validation prints them, or as the report reads
// them back).

/// An axle load `rel_error` = measured / Table 5 - 1.
constexpr bool axleLoadPasses(double rel_error) {
  return rel_error >= -pass_bands::kAxleLoadTolerance && rel_error <= pass_bands::kAxleLoadTolerance;
}
constexpr bool frontSharePasses(double front_pct, double table_front_pct) {
  const double d = front_pct - table_front_pct;
  return d >= -pass_bands::kFrontShareTolerancePts && d <= pass_bands::kFrontShareTolerancePts;
}
constexpr bool coastDownPasses(double rolling_resistance_pct, double r2) {
  return r2 > pass_bands::kCoastDownMinR2 && pass_bands::kRollingResistancePct.contains(rolling_resistance_pct);
}
/// `ratio` = measured / modelled bounce frequency.
constexpr bool bounceFrequencyPasses(double ratio) {
  return ratio - 1.0 >= -pass_bands::kBounceFrequencyTolerance && ratio - 1.0 <= pass_bands::kBounceFrequencyTolerance;
}
constexpr bool headingPasses(double max_heading_change_deg) {
  return max_heading_change_deg <= pass_bands::kMaxHeadingChangeDeg;
}
/// The joint errors of the first and the last second: small and not growing.
constexpr bool jointErrorsPass(double pos_first_m, double pos_last_m, double ang_first_rad, double ang_last_rad) {
  using namespace pass_bands;
  const bool grows = pos_last_m > kJointErrorGrowth * pos_first_m + kJointErrorSlack ||
                     ang_last_rad > kJointErrorGrowth * ang_first_rad + kJointErrorSlack;
  return !grows && pos_first_m < kMaxJointErrorM && pos_last_m < kMaxJointErrorM && ang_first_rad < kMaxJointErrorRad &&
         ang_last_rad < kMaxJointErrorRad;
}
constexpr bool batterPasses(double left_deg, double right_deg) {
  return pass_bands::kBatterDeg.contains(left_deg) && pass_bands::kBatterDeg.contains(right_deg);
}
/// The friction pair the tilt box is calibrated with (its band applies).
constexpr bool isTiltBoxCalibration(double mu_s, double mu_r) {
  return mu_s == pass_bands::kTiltBoxMuS && mu_r == pass_bands::kTiltBoxMuR;
}
constexpr bool tiltPasses(bool slid, double tilt_deg) { return slid && pass_bands::kTiltDeg.contains(tilt_deg); }
constexpr bool backAnalysisSidePasses(double climb_m, double disp_m) {
  return pass_bands::kClimbM.contains(climb_m) && pass_bands::kDispM.contains(disp_m);
}

// Checks on the results (pass_bands.cpp).

/// Both axle loads and the front share.
bool passes(const AxleLoads& a);
bool passes(const CoastDownResult& r);
bool passes(const BounceResult& r);
/// Heading and joint errors, over at least `required_distance_m`.
bool passes(const StraightLineResult& r, double required_distance_m);
/// Both batter angles (a Table 8 berm; the back analysis' is not checked).
bool passes(const BermReport& b);
/// The band with the calibrated friction pair; nullopt for another pair.
std::optional<bool> passes(const TiltBoxResult& r, double mu_s, double mu_r);
/// One side of the back analysis.
bool passes(const SideFigures& s);

}  // namespace berm_sim
