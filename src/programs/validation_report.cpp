// The Markdown report of `berm_sim validate all`: each figure beside its
// published target and tolerance (model.md sections 3 and 4), plus charts.
#include "validation_report.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "berm_sim/assets/output_files.h"
#include "berm_sim/assets/json_line.h"
#include "berm_sim/study/package_files.h"
#include "berm_sim/study/pass_bands.h"

namespace berm_sim {

namespace {

std::string num(double v, int digits = 3) {
  if (!std::isfinite(v)) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

/// "lo-hi" of a band.
std::string band(const PassBand& b) { return num(b.lo) + "-" + num(b.hi); }

/// A relative tolerance as "5 %".
std::string percent(double rel) { return num(100.0 * rel) + " %"; }

struct Table {
  std::ostringstream md;
  int passed = 0, failed = 0;
  void row(const std::string& validation, const std::string& figure, const std::string& value,
           const std::string& target, const std::string& tolerance, int pass /* 1, 0, -1: no check */) {
    if (pass == 1) ++passed;
    if (pass == 0) ++failed;
    md << "| " << validation << " | " << figure << " | " << value << " | " << target << " | " << tolerance << " | "
       << (pass == 1 ? "pass" : pass == 0 ? "**FAIL**" : "-") << " |\n";
  }
};

/// A number of a validation's JSON; NaN when missing or null.
double d(const Json& y, const char* key) {
  const auto it = y.find(key);
  return it != y.end() && it->is_number() ? it->get<double>() : NAN;
}

std::string str(const Json& y, const char* key) {
  const auto it = y.find(key);
  return it != y.end() && it->is_string() ? it->get<std::string>() : std::string();
}

bool flag(const Json& y, const char* key) {
  const auto it = y.find(key);
  return it != y.end() && it->is_boolean() && it->get<bool>();
}

/// y[key], or an empty object.
const Json& child(const Json& y, const char* key) {
  static const Json kEmpty = Json::object();
  const auto it = y.find(key);
  return it != y.end() && it->is_object() ? *it : kEmpty;
}

void truckStatic(Table& t, const Json& y) {
  const Json& states = child(y, "states");
  for (auto it = states.begin(); it != states.end(); ++it) {
    const std::string& st = it.key();
    const Json& s = it.value();
    const std::string v = "truck-static (" + st + ")";
    const double ef = d(s, "front_error_pct"), er = d(s, "rear_error_pct");
    const std::string tol = percent(pass_bands::kAxleLoadTolerance);
    t.row(v, "front axle load [kN]", num(d(s, "front_kN"), 4), num(d(s, "table5_front_kN"), 4) + " (Table 5)", tol,
          axleLoadPasses(ef / 100.0));
    t.row(v, "rear axle load [kN]", num(d(s, "rear_kN"), 4), num(d(s, "table5_rear_kN"), 4) + " (Table 5)", tol,
          axleLoadPasses(er / 100.0));
    const double fp = d(s, "front_pct"), tp = d(s, "table5_front_pct");
    t.row(v, "front share [%]", num(fp, 4), num(tp, 4) + " (Table 5)",
          num(pass_bands::kFrontShareTolerancePts) + " points", frontSharePasses(fp, tp));
  }
}

void coastDown(Table& t, const Json& y) {
  const double rr = d(y, "rolling_resistance_pct"), r2 = d(y, "r2");
  t.row("coast-down", "rolling resistance [% of weight]", num(rr),
        band(pass_bands::kRollingResistancePct) + " (the study's model, ~0.5)", "band",
        pass_bands::kRollingResistancePct.contains(rr));
  t.row("coast-down", "linearity of the decay R^2", num(r2, 5), "> " + num(pass_bands::kCoastDownMinR2), "-",
        r2 > pass_bands::kCoastDownMinR2);
}

void suspensionDrop(Table& t, const Json& y) {
  const double f = d(y, "f_measured_hz"), ref = d(y, "f_heave_2dof_hz");
  t.row("suspension-drop", "bounce frequency [Hz]", num(f), num(ref) + " (heave-pitch model)",
        percent(pass_bands::kBounceFrequencyTolerance), bounceFrequencyPasses(f / ref));
  t.row("suspension-drop", "damping ratio", num(d(y, "damping_ratio_measured")), "-", "-", -1);
}

void straightLine(Table& t, const Json& y) {
  const double hd = d(y, "max_heading_change_deg");
  t.row("straight-line", "heading change over 100 m [deg]", num(hd), "0",
        num(pass_bands::kMaxHeadingChangeDeg) + " deg", headingPasses(hd));
  const double je = std::max(d(y, "joint_error_first_m"), d(y, "joint_error_last_m"));
  const double ja = std::max(d(y, "joint_angle_first_rad"), d(y, "joint_angle_last_rad"));
  // The verdict on growth is the validation's own (its "pass").
  t.row("straight-line", "joint position error [m]", num(je), "0",
        num(pass_bands::kMaxJointErrorM) + " m, not growing", flag(y, "pass") || je < pass_bands::kMaxJointErrorM);
  t.row("straight-line", "joint angle error [rad]", num(ja), "0",
        num(pass_bands::kMaxJointErrorRad) + " rad, not growing",
        flag(y, "pass") || ja < pass_bands::kMaxJointErrorRad);
}

void bermRelax(Table& t, const Json& y) {
  const std::string v = "berm-relax (" + str(y, "geometry") + " H " + num(d(y, "height_m")) + " m, " +
                        num(d(y, "length_m")) + " m, PSD x " + num(d(y, "psd_scale")) + ", " +
                        num(d(y, "particles"), 7) + " particles)";
  for (const char* side : {"left", "right"}) {
    const double a = d(y, side[0] == 'l' ? "batter_deg_left" : "batter_deg_right");
    t.row(v, std::string("relaxed batter angle, ") + side + " [deg]", num(a, 4), "~37 (the study)",
          band(pass_bands::kBatterDeg), pass_bands::kBatterDeg.contains(a));
  }
  t.row(v, "packing fraction", num(d(y, "packing_fraction")), "~0.6 (model.md section 5)", "-", -1);
}

void tiltBox(Table& t, const Json& y) {
  const std::string v = "tilt-box (mu_s " + num(d(y, "mu_s")) + ", mu_r " + num(d(y, "mu_r")) + ", rig " +
                        num(d(y, "rig_inside_m")) + " m, " + num(d(y, "particles"), 7) + " particles)";
  const double a = d(y, "tilt_deg");
  // The band applies to the calibration itself: its friction pair on the full rig.
  const bool calibrated =
      isTiltBoxCalibration(d(y, "mu_s"), d(y, "mu_r")) && d(y, "rig_inside_m") == pass_bands::kTiltBoxRigInsideM;
  t.row(v, "tilt angle at slide [deg]", num(a, 4), band(pass_bands::kTiltDeg) + " (measured)", "band",
        calibrated ? pass_bands::kTiltDeg.contains(a) : -1);
}

void backAnalysis(Table& t, const Json& y) {
  const std::string v = "back-analysis (" + str(y, "resolution") + ", " + num(d(y, "particles"), 7) +
                        " particles, " + num(d(y, "length_m")) + " m)";
  const Json& m = child(y, "measured");
  const Json& sm = child(y, "study_model");
  struct F {
    const char* key;
    const char* name;
    const char* model;
    PassBand band;
  };
  using pass_bands::kClimbM;
  using pass_bands::kDispM;
  for (const F f : {F{"climb_m_left", "wheel climb, left [m]", "climb_m", kClimbM},
                    F{"climb_m_right", "wheel climb, right [m]", "climb_m", kClimbM},
                    F{"disp_m_left", "wheel displacement, left [m]", "disp_m", kDispM},
                    F{"disp_m_right", "wheel displacement, right [m]", "disp_m", kDispM}}) {
    const double val = d(y, f.key), meas = d(m, f.key);
    char target[128];
    std::snprintf(target, sizeof target, "%s measured (study model %s); band %s", num(meas).c_str(),
                  num(d(sm, f.model)).c_str(), band(f.band).c_str());
    t.row(v, f.name, num(val) + " (" + num(100.0 * (val / meas - 1.0), 2) + " %)", target, "band",
          f.band.contains(val));
  }
}

void writeCoastDownCsv(const std::string& dir, const Json& y) {
  if (!y.contains("t_s") || !y.contains("speed_m_s")) return;
  const Json& t = y["t_s"];
  const Json& v = y["speed_m_s"];
  std::ostringstream o;
  o << "t_s,speed_m_s\n";
  for (std::size_t i = 0; i < t.size() && i < v.size(); ++i) o << t[i].get<double>() << "," << v[i].get<double>() << "\n";
  writeFileAtomically(dir + "/coast_down.csv", o.str());
}

}  // namespace

bool writeValidationReport(const std::string& dir, const std::vector<Json>& results, const std::string& settings) {
  makeDirectories(dir);
  Table t;
  for (const Json& y : results) {
    const std::string name = str(y, "validation");
    if (name == "truck-static") truckStatic(t, y);
    else if (name == "coast-down") {
      coastDown(t, y);
      writeCoastDownCsv(dir, y);
    } else if (name == "suspension-drop") suspensionDrop(t, y);
    else if (name == "straight-line") straightLine(t, y);
    else if (name == "berm-relax") bermRelax(t, y);
    else if (name == "tilt-box") tiltBox(t, y);
    else if (name == "back-analysis") backAnalysis(t, y);
  }

  // Charts from the CSVs next to the report (python3-matplotlib).
  std::string charts;
  try {
    const std::string script = packageFile("scripts/validation_charts", "the validation chart script");
    const std::string cmd = "PATH=/usr/bin:$PATH python3 '" + script + "' '" + dir + "'";
    if (std::system(cmd.c_str()) != 0) std::fprintf(stderr, "berm_sim: validation charts failed: %s\n", cmd.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "berm_sim: no validation charts: %s\n", e.what());
  }
  for (const char* c : {"coast_down", "back_analysis"}) {
    if (fileExists(dir + "/" + c + ".png")) charts += std::string("![") + c + "](" + c + ".png)\n\n";
  }

  std::ostringstream md;
  md << "# berm_sim validation report\n\n"
     << "Written by `berm_sim validate all`. " << settings << "\n\n"
     << "Each figure beside its target (model.md sections 3 and 4) and tolerance. \"-\" in the last column: a "
        "figure without a published tolerance, shown for comparison, or a run that is not the calibration "
        "itself (a reduced rig, another friction pair).\n\n"
     << "**" << t.passed << " checks passed, " << t.failed << " failed.**\n\n"
     << "| validation | figure | value | target | tolerance | result |\n|---|---|---|---|---|---|\n"
     << t.md.str() << "\n";
  if (!charts.empty()) md << "## Charts\n\n" << charts;
  md << "## Raw results\n\nOne JSON object per validation, as `berm_sim validate` prints them.\n\n```json\n";
  for (const Json& r : results) md << jsonLine(r) << "\n";
  md << "```\n";
  writeFileAtomically(dir + "/report.md", md.str());
  return t.failed == 0;
}

}  // namespace berm_sim
