// The berm_sim command line (no roscore needed). See docs/cli.md.
//
//   berm_sim validate [truck-static] [coast-down] [suspension-drop] [straight-line]
//                     [berm-relax] [tilt-box] [options]
//   berm_sim run [options]                      (run_command.cpp)
//   berm_sim sweep [options]                    (sweep_command.cpp)
//   berm_sim sweep-task LIST [INDEX]            (sweep_command.cpp)
//
// Prints one JSON object per validation on stdout; progress goes to stderr.
// Exit status: 0 all checks passed, 1 a check failed, 2 bad usage, 3 an
// input file was rejected or the simulation blew up.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

#include "berm_sim/assets/asset_error.h"
#include "berm_sim/assets/berm_file.h"
#include "berm_sim/assets/json_line.h"
#include "berm_sim/assets/materials_config.h"
#include "berm_sim/assets/output_files.h"
#include "berm_sim/assets/psd.h"
#include "berm_sim/study/berm.h"
#include "berm_sim/study/fill_progress.h"
#include "berm_sim/study/package_files.h"
#include "berm_sim/study/pass_bands.h"
#include "berm_sim/study/run_profile.h"
#include "berm_sim/study/scenario.h"
#include "berm_sim/study/tilt_box.h"
#include "berm_sim/study/truck_validation.h"
#include "cli.h"
#include "validation_report.h"
#include "omp_wait_policy.h"
#include "commands.h"

namespace {

using namespace berm_sim;

const char* kUsage =
    "usage: berm_sim validate [NAME...] [options]\n"
    "       berm_sim run [options]      (one truck-berm run; berm_sim run --help)\n"
    "       berm_sim render-bag BAG --out DIR   (frames of a recorded run; --help)\n"
    "       berm_sim sweep [options]    (speed sweeps, critical velocities, design charts;\n"
    "                                    berm_sim sweep --help)\n"
    "       berm_sim sweep-task LIST [I]  (one array task of a Slurm sweep; --help)\n"
    "       berm_sim help-params [--markdown cli|ros]  (the run parameters' table; --help)\n"
    "\n"
    "Validations (default: the four truck validations; the rock ones are named):\n"
    "  truck-static   static weight distribution on flat terrain, empty and loaded\n"
    "                 (model.md Table 5: within 5 %, front share within 2 points)\n"
    "  coast-down     loaded truck released at 50 km/h in neutral on flat terrain;\n"
    "                 after a 5 s transient, 20 s of coasting: linear speed decay\n"
    "                 (R^2 > 0.98), rolling resistance 0.4-0.6 % of the weight (the\n"
    "                 study's model; the tyres' rolling resistance is calibrated to it)\n"
    "  suspension-drop  loaded truck dropped 0.2 m: bounce frequency within 10 % of\n"
    "                 the heave-pitch model of the springs and the sprung mass\n"
    "  straight-line  loaded truck at 60 km/h for 100 m: heading within 0.5 deg,\n"
    "                 joint errors below 1e-3 m / 1e-3 rad and not growing\n"
    "  berm-relax     generates a berm in its 40 deg mould, removes the mould and\n"
    "                 relaxes it (default Tri H = 2 m, 30 m, full PSD: ~60,000\n"
    "                 particles, ~10 min on 2 threads): relaxed batter 35-39 deg on both sides\n"
    "  tilt-box       tilt-box calibration (PSD x 0.1, ~90,000 particles, ~70 min\n"
    "                 on 2 threads, ~45 min with --start-deg 30): with mu_s 0.5,\n"
    "                 mu_r 0.2 the upper compartment slides off (its total slide\n"
    "                 passes 10 mm) at 39-43 deg\n"
    "  back-analysis  the full-scale test: the loaded truck reversing at 11.5 km/h into\n"
    "                 a 1.8 m trapezium (top 3.2 m, base 9.5 m, 30 m): wheel climb and\n"
    "                 displacement per side, beside the measured 0.70/0.57 m and\n"
    "                 1.64/2.03 m (default PSD x 2, coarse; --psd-scale 1 for full);\n"
    "                 passes with a climb of 0.50-0.75 m and a displacement of\n"
    "                 1.45-2.10 m on each side\n"
    "  all            every validation above, then a Markdown report (--report DIR,\n"
    "                 default validation/: report.md with each figure beside its\n"
    "                 target and tolerance, charts); hours at the defaults, --quick\n"
    "                 for the reduced suite (berm-relax 3 m, the reduced tilt rig,\n"
    "                 back-analysis on 10 m: well under an hour)\n"
    "\n"
    "Options:\n"
    "  --config FILE  truck extension file (default: the package's config/truck.yaml)\n"
    "  --threads N    solver threads, 1-256 (default 1)\n"
    "  --h SECONDS    time step (default 0.001)\n"
    "  --speed KMH    coast-down initial speed (default 50)\n"
    "  --duration S   coast-down duration (default 20)\n"
    "  --samples      coast-down: add the speed samples (every 0.1 s) as t_s, speed_m_s\n"
    "  --seed N       berm-relax, tilt-box, back-analysis: sampling and insertion seed, an integer\n"
    "                 in [0, 9e15] (default 1)\n"
    "  --psd FILE     berm-relax, tilt-box, back-analysis: PSD file (default config/psd/waste_rock.yaml)\n"
    "  --psd-scale F  berm-relax, tilt-box, back-analysis: PSD scale factor, at most 4\n"
    "                 (default 1, 0.1 and 2); a coarser factor is a quicker approximation\n"
    "  --materials FILE  berm-relax, tilt-box, back-analysis: contact materials (default config/materials.yaml)\n"
    "  --geometry T   berm-relax: Tri, Tra1, Tra2 or BackAnalysis (the back analysis'\n"
    "                 trapezium, for a berm file to run it on; no batter check)\n"
    "                 (default Tri)\n"
    "  --height M     berm-relax: berm height H (default 2)\n"
    "  --length M     berm-relax, back-analysis: berm length (default 30)\n"
    "  --save FILE    berm-relax, back-analysis: write the relaxed berm state (berm file)\n"
    "  --berm-file FILE  back-analysis: run on this saved berm (from --save) instead of\n"
    "                 generating one; its PSD scale and length win\n"
    "  --impact-joints J  back-analysis: free (default) leaves the compliant joints (tyre\n"
    "                 locks, struts) out of the impact stage, held keeps them at\n"
    "                 velocity level (docs/fidelity.md)\n"
    "  --impact-velocity V  back-analysis: incoming normal speed that makes a contact an\n"
    "                 impact, m/s (default 0.05; a large value turns the impact stage\n"
    "                 off; an ablation, docs/fidelity.md)\n"
    "  --impacts W    back-analysis, tilt-box: which approaching contacts with a dynamic\n"
    "                 body (tyres, the upper frame) can be impacts: onset (default: only\n"
    "                 those that were not pushing in the previous step) or all (before\n"
    "                 2026-12-25; an ablation, docs/fidelity.md)\n"
    "  --impact-substages N  back-analysis: impact sub-stages per step, 1-64 (default 16;\n"
    "                 1: only the contacts approaching at the step's start; an ablation)\n"
    "  --active-set V back-analysis: active-set sweeps, m/s (default 0.0001; 0: every\n"
    "                 contact every sweep; docs/physics.md)\n"
    "  --mu-s X       tilt-box: rock-rock surface friction (default 0.5)\n"
    "  --mu-r X       tilt-box: rock-rock rolling resistance (default 0.2)\n"
    "  --tilt-rate D  tilt-box: tilt rate (default 2 deg/s)\n"
    "  --start-deg D  tilt-box: angle the rig is set to before tilting (default 0)\n"
    "  --slip-window S  tilt-box: slid off at 10 mm within the last S seconds instead\n"
    "                 of 10 mm in all (default 0: in all; S from --h to 10)\n"
    "  --iterations N berm-relax, tilt-box, back-analysis: PGS sweeps per step, at most\n"
    "                 (default 50)\n"
    "  --rig-inside M tilt-box: inside width of the compartments (default 0.72)\n"
    "  --rig-height M tilt-box: height of each compartment (default 0.2)\n"
    "  --report DIR   all: the report folder (default validation)\n"
    "  --quick        all: the reduced suite\n"
    "  --file FILE    a YAML map of these options (threads: 2, quick: yes, ...; the\n"
    "                 command line overrides it; the validations are named on it)\n"
    "  (--h defaults: 0.001 s for the truck, 0.005 s berm-relax, 0.002 s tilt-box)\n"
    "  -h, --help     this text\n";

[[noreturn]] void usageError(const std::string& msg) { cli::usageError(msg, kUsage); }

double parseNumber(const std::string& opt, const char* text) { return cli::parseNumber(opt, text, kUsage); }

struct Options {
  std::vector<std::string> names;
  std::string config;
  int threads = 1;
  double h = 0.0;  // 0: the validation's default
  double speed_kmh = 50.0;
  double duration_s = 20.0;
  bool samples = false;
  std::uint64_t seed = 1;
  std::string psd_file, materials_file, save_file, berm_file;
  bool impact_held = false;
  double impact_velocity = -1.0;  // negative: World's default
  int impact_substages = -1;
  bool impact_onset = true;
  double active_set = runDefault(RunParam::active_set);
  double psd_scale = 0.0;  // 0: the validation's default
  std::string geometry = "Tri";
  double height_m = 2.0, length_m = 30.0;
  bool length_set = false;
  double mu_s = 0.5, mu_r = 0.2;
  double tilt_rate_deg_s = 2.0, start_deg = 0.0, slip_window_s = 0.0;
  int iterations = 0;  // 0: the validation's default
  double rig_inside = 0.72, rig_height = 0.2;
  bool all = false, quick = false;
  std::string report_dir = "validation";
  double hOr(double dflt) const { return h > 0.0 ? h : dflt; }
};

/// The validations' JSON objects: each printed on stdout as one line, and
/// kept for the `validate all` report.
struct Emitted {
  std::vector<Json> lines;
  void operator()(Json j) {
    std::fputs((jsonLine(j) + "\n").c_str(), stdout);
    std::fflush(stdout);
    lines.push_back(std::move(j));
  }
};

/// printf's %.*f and %.*g as JSON numbers (null when not finite).
Json fx(double v, int decimals) { return jsonFixed(v, decimals); }
Json sg(double v, int digits = 6) { return jsonSig(v, digits); }

bool printTruckStatic(const Options& o, Emitted& emit) {
  std::fprintf(stderr, "berm_sim: truck-static: settling the empty and the loaded truck (6 s + 2 s averaging each)\n");
  TruckStaticOptions so;
  so.config_file = o.config;
  so.h = o.hOr(1e-3);
  so.threads = o.threads;
  const std::vector<AxleLoads> loads = runTruckStatic(so);
  bool pass = true;
  Json states = Json::object();
  for (const AxleLoads& a : loads) {
    const double table_pct = 100.0 * a.table_front_kN / (a.table_front_kN + a.table_rear_kN);
    const double ef = a.front_kN / a.table_front_kN - 1.0, er = a.rear_kN / a.table_rear_kN - 1.0;
    const bool ok = passes(a);
    pass = pass && ok;
    states[a.state] = Json{{"front_kN", fx(a.front_kN, 1)},        {"rear_kN", fx(a.rear_kN, 1)},
                           {"total_kN", fx(a.total_kN, 1)},        {"front_pct", fx(a.front_pct, 2)},
                           {"weight_kN", fx(a.weight_kN, 1)},      {"table5_front_kN", fx(a.table_front_kN, 0)},
                           {"table5_rear_kN", fx(a.table_rear_kN, 0)}, {"table5_front_pct", fx(table_pct, 2)},
                           {"front_error_pct", fx(100 * ef, 2)},   {"rear_error_pct", fx(100 * er, 2)},
                           {"max_speed_m_s", sg(a.max_speed_m_s, 2)}, {"pass", ok}};
  }
  emit(Json{{"validation", "truck-static"}, {"states", states}, {"h_s", sg(o.hOr(1e-3))}, {"pass", pass}});
  return pass;
}

bool printSuspensionDrop(const Options& o, Emitted& emit) {
  std::fprintf(stderr, "berm_sim: suspension-drop: loaded truck, 0.2 m drop, 6 s recorded\n");
  BounceOptions bo;
  bo.config_file = o.config;
  bo.h = o.hOr(1e-3);
  bo.threads = o.threads;
  const BounceResult r = runBounceTest(bo);
  const double ratio = r.f_measured_hz / r.f_heave_2dof_hz;
  const bool pass = passes(r);
  emit(Json{{"validation", "suspension-drop"},
            {"state", r.state},
            {"drop_m", fx(bo.drop_height, 2)},
            {"sprung_mass_t", fx(r.sprung_mass_kg / 1e3, 1)},
            {"k_total_N_m", sg(r.k_total, 4)},
            {"f_heave_1dof_hz", fx(r.f_heave_1dof_hz, 4)},
            {"f_heave_2dof_hz", fx(r.f_heave_2dof_hz, 4)},
            {"f_measured_hz", fx(r.f_measured_hz, 4)},
            {"ratio", fx(ratio, 4)},
            {"damping_ratio_measured", fx(r.damping_ratio_measured, 3)},
            {"max_drop_m", fx(r.max_drop_m, 3)},
            {"h_s", sg(o.hOr(1e-3))},
            {"pass", pass}});
  return pass;
}

bool printStraightLine(const Options& o, Emitted& emit) {
  std::fprintf(stderr, "berm_sim: straight-line: loaded truck, 60 km/h, 100 m\n");
  StraightLineOptions so;
  so.config_file = o.config;
  so.h = o.hOr(1e-3);
  so.threads = o.threads;
  const StraightLineResult r = runStraightLine(so);
  const bool pass = passes(r, so.distance_m);
  emit(Json{{"validation", "straight-line"},
            {"state", r.state},
            {"initial_speed_kmh", fx(3.6 * r.initial_speed_m_s, 2)},
            {"final_speed_kmh", fx(3.6 * r.final_speed_m_s, 2)},
            {"distance_m", fx(r.distance_m, 2)},
            {"duration_s", fx(r.duration_s, 3)},
            {"max_heading_change_deg", fx(r.max_heading_change_deg, 4)},
            {"max_lateral_drift_m", fx(r.max_lateral_drift_m, 4)},
            {"joint_error_first_m", sg(r.joint_pos_first_m, 3)},
            {"joint_error_last_m", sg(r.joint_pos_last_m, 3)},
            {"joint_angle_first_rad", sg(r.joint_ang_first_rad, 3)},
            {"joint_angle_last_rad", sg(r.joint_ang_last_rad, 3)},
            {"h_s", sg(o.hOr(1e-3))},
            {"pass", pass}});
  return pass;
}

bool printCoastDown(const Options& o, Emitted& emit) {
  std::fprintf(stderr, "berm_sim: coast-down: loaded truck, %.1f km/h, %.1f s\n", o.speed_kmh, o.duration_s);
  CoastDownOptions co;
  co.config_file = o.config;
  co.h = o.hOr(1e-3);
  co.threads = o.threads;
  co.speed_kmh = o.speed_kmh;
  co.duration_s = o.duration_s;
  const CoastDownResult r = runCoastDown(co);
  const bool pass = passes(r);
  Json j{{"validation", "coast-down"},
         {"state", r.state},
         {"release_speed_kmh", fx(3.6 * r.release_speed_m_s, 2)},
         {"initial_speed_kmh", fx(3.6 * r.initial_speed_m_s, 2)},
         {"final_speed_kmh", fx(3.6 * r.final_speed_m_s, 2)},
         {"duration_s", sg(r.duration_s)},
         {"deceleration_m_s2", fx(r.deceleration_m_s2, 5)},
         {"rolling_resistance_pct", fx(r.rolling_resistance_pct, 3)},
         {"r2", fx(r.r2, 5)},
         {"distance_m", fx(r.distance_m, 1)},
         {"max_heading_change_deg", fx(r.max_heading_change_deg, 3)},
         {"h_s", sg(o.hOr(1e-3))},
         {"pass", pass}};
  if (o.samples) {
    Json t = Json::array(), v = Json::array();
    for (const double x : r.t) t.push_back(fx(x, 2));
    for (const double x : r.v) v.push_back(fx(x, 5));
    j["t_s"] = std::move(t);
    j["speed_m_s"] = std::move(v);
  }
  emit(std::move(j));
  return pass;
}

Psd psdFor(const Options& o, double dflt_scale) {
  const std::string file = o.psd_file.empty() ? packageFile("config/psd/waste_rock.yaml", "default PSD") : o.psd_file;
  const double f = o.psd_scale > 0.0 ? o.psd_scale : dflt_scale;
  return f == 1.0 ? loadPsd(file) : scaled(loadPsd(file), f);
}

MaterialsConfig materialsFor(const Options& o) {
  return loadMaterials(o.materials_file.empty() ? packageFile("config/materials.yaml", "default materials")
                                                : o.materials_file);
}

bool printBermRelax(const Options& o, Emitted& emit) {
  const double scale = o.psd_scale > 0.0 ? o.psd_scale : 1.0;
  BermSpec spec;
  // The back analysis' trapezium (its 29.7 deg batter is below the angle of
  // repose: no batter check), or a Table 8 berm.
  const bool back_analysis = o.geometry == "BackAnalysis";
  if (back_analysis) {
    spec.geometry = backAnalysisBerm();
    spec.geometry.length = o.length_m;
  } else {
    spec.geometry = bermGeometry(o.geometry, o.height_m, o.length_m);
  }
  spec.psd = psdFor(o, 1.0);
  spec.psd_scale = scale;
  spec.seed = o.seed;
  spec.threads = o.threads;
  World::Settings settings;
  // NDEM step limit (model.md section 1): h < eps d_min / v_n with eps = 0.05
  // and v_n ~ 0.5 m/s while settling: 6e-3 s for d_min = 60 mm, scaled with
  // the PSD.
  settings.h = o.hOr(5e-3 * std::min(1.0, scale));
  settings.iterations = o.iterations > 0 ? o.iterations : 50;
  settings.tolerance = 1e-4;
  World world(settings);
  const BermMaterials mats = setupBermMaterials(world.materials(), materialsFor(o));
  std::fprintf(stderr, "berm_sim: berm-relax: %s H = %g m, L = %g m, PSD x %g, h = %g s, %d thread(s)\n",
               spec.geometry.type.c_str(), spec.geometry.height, spec.geometry.length, scale, settings.h, o.threads);
  FillProgressPrinter printer("berm_sim: berm-relax");
  spec.progress = std::ref(printer);  // one printer (one clock) for every phase
  const BermReport b = generateBerm(spec, world, mats);
  std::fprintf(stderr, "berm_sim: berm-relax: the worlds' heap at its peak:\n%s",
               memoryTable(b.memory_peak, b.particles).c_str());
  if (!o.save_file.empty()) {
    BermState st;
    st.params = bermParams(spec, world.settings());
    st.particles = world.particles();
    st.materials = bermMaterialNames(world.materials());
    saveBermState(o.save_file, st);
    std::fprintf(stderr, "berm_sim: berm-relax: saved %s\n", o.save_file.c_str());
  }
  const bool pass = back_analysis || passes(b);
  emit(Json{{"validation", "berm-relax"},
            {"geometry", spec.geometry.type},
            {"height_m", sg(spec.geometry.height)},
            {"top_width_m", sg(spec.geometry.top_width)},
            {"length_m", sg(spec.geometry.length)},
            {"mould_batter_deg", sg(spec.geometry.batter_deg)},
            {"psd_scale", sg(scale)},
            {"seed", spec.seed},
            {"particles", b.particles},
            {"unplaced", b.unplaced},
            {"removed_above_crest", b.removed_above_crest},
            {"packing_fraction", fx(b.packing_fraction, 4)},
            {"crest_height_m", fx(b.crest_height_m, 3)},
            {"base_width_m", fx(b.base_width_m, 3)},
            {"batter_deg_left", fx(b.batter_deg_left, 2)},
            {"batter_deg_right", fx(b.batter_deg_right, 2)},
            {"fill_s", fx(b.fill_s, 2)},
            {"relax_s", fx(b.relax_s, 2)},
            {"relax_settled", b.relax_settled},
            {"relax_exclude_fraction", sg(spec.relax_exclude_fraction)},
            {"ke_threshold_j", sg(b.ke_threshold_j_per_particle, 3)},
            {"relax_ke_threshold_j", sg(b.relax_ke_threshold_j, 3)},
            {"final_ke_criterion_j", sg(b.final_ke_criterion_j, 3)},
            {"final_ke_per_particle_j", sg(b.final_ke_per_particle_j, 3)},
            {"ravelling", b.ravelling},
            {"final_max_speed_m_s", sg(b.final_max_speed_m_s, 3)},
            {"h_s", sg(settings.h)},
            {"threads", o.threads},
            {"wall_s", fx(b.wall_s, 1)},
            {"heap_peak_mb", fx(1e-6 * static_cast<double>(b.memory_peak.total()), 1)},
            {"target_deg", Json::array({pass_bands::kBatterDeg.lo, pass_bands::kBatterDeg.hi})},
            {"pass", back_analysis ? Json(nullptr) : Json(pass)}});
  return pass;
}

bool printBackAnalysis(const Options& o, Emitted& emit) {
  ScenarioSpec s;
  s.scenario = Scenario::BackAnalysis;
  s.berm = backAnalysisBerm();
  s.berm.length = o.length_set ? o.length_m : 30.0;
  s.speed_kmh = 11.5;
  s.psd_scale = o.psd_scale > 0.0 ? o.psd_scale : 2.0;
  s.resolution = resolutionLabel(s.psd_scale);
  s.psd = psdFor(o, s.psd_scale);
  s.seed = o.seed;
  s.threads = o.threads;
  s.truck_config = o.config;
  s.materials_file = o.materials_file;
  s.berm_file = o.berm_file;
  s.save_berm_file = o.save_file;
  s.impact_holds_compliant = o.impact_held;
  s.impact_velocity = o.impact_velocity;
  s.impact_substages = o.impact_substages;
  s.impact_onset_only = o.impact_onset;
  s.active_threshold = o.active_set;
  s.max_time_s = 6.0;
  s.h = o.hOr(1e-3);
  if (o.iterations > 0) s.iterations = o.iterations;
  if (s.berm_file.empty())
    std::fprintf(stderr, "berm_sim: back-analysis: reversing at 11.5 km/h into the 1.8 m trapezium (%g m long), PSD x %g\n",
                 s.berm.length, s.psd_scale);
  else  // the berm file's length and PSD scale win (printed in the result)
    std::fprintf(stderr, "berm_sim: back-analysis: reversing at 11.5 km/h into the 1.8 m trapezium of %s\n",
                 s.berm_file.c_str());
  // The berm is generated first: at the full PSD that takes many minutes,
  // so its phases are printed as for berm-relax.
  FillProgressPrinter berm_printer("berm_sim: back-analysis: berm");
  s.berm_progress = std::ref(berm_printer);
  const auto wall0 = std::chrono::steady_clock::now();
  double next = 0.0;
  s.progress = [&](double t, double v, double x) {
    if (t + 1e-9 < next) return;
    next += 0.5;
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    std::fprintf(stderr, "berm_sim: back-analysis: t %.2f s, speed %.2f km/h, wheel x %.2f m, %.0f s wall\n", t,
                 3.6 * v, x, wall);
  };
  const ScenarioResult r = runScenario(s);
  if (o.all) writeScenarioOutputs(o.report_dir + "/back_analysis", r);
  SideFigures l, rt;
  sideFigures(r, l, rt);
  const bool pass = passes(l) && passes(rt);
  using pass_bands::kClimbM;
  using pass_bands::kDispM;
  emit(Json{{"validation", "back-analysis"},
            {"climb_m_left", fx(l.climb_m, 3)},
            {"climb_m_right", fx(rt.climb_m, 3)},
            {"disp_m_left", fx(l.disp_m, 3)},
            {"disp_m_right", fx(rt.disp_m, 3)},
            {"resolution", r.resolution},
            {"psd_scale", sg(r.psd_scale)},
            {"particles", r.particles},
            {"length_m", sg(r.length_m)},
            {"measured", Json{{"climb_m_left", 0.70}, {"climb_m_right", 0.57}, {"disp_m_left", 1.64}, {"disp_m_right", 2.03}}},
            {"study_model", Json{{"climb_m", 0.54}, {"disp_m", 1.6}}},
            {"stopped", r.stopped},
            {"end_reason", r.end_reason},
            {"first_contact_t_s", fx(r.first_contact_t, 3)},
            {"h_s", sg(s.h)},
            {"iterations", s.iterations},
            {"impact_joints", s.impact_holds_compliant ? "held" : "free"},
            {"impact_velocity", sg(s.impact_velocity >= 0.0 ? s.impact_velocity : WorldSettings().impact_velocity)},
            {"impact_substages", s.impact_substages >= 1 ? s.impact_substages : WorldSettings().impact_substages},
            {"impacts", s.impact_onset_only ? "onset" : "all"},
            {"active_set", sg(s.active_threshold)},
            {"seed", s.seed},
            {"mean_sweeps", fx(r.mean_sweeps, 2)},
            {"active_batch_share", fx(r.active_batch_share, 3)},
            {"max_residual_during_impact", sg(r.max_residual_impact, 3)},
            {"stop_time_s", fx(r.stop_time_s, 3)},
            {"pass_band", Json{{"climb_m", Json::array({kClimbM.lo, kClimbM.hi})},
                               {"disp_m", Json::array({kDispM.lo, kDispM.hi})}}},
            {"pass", pass},
            {"wall_s", fx(r.wall_s, 1)}});
  return pass;
}

bool printTiltBox(const Options& o, Emitted& emit) {
  TiltBoxSpec spec;
  spec.psd_scale = o.psd_scale > 0.0 ? o.psd_scale : 0.1;
  spec.psd = psdFor(o, 0.1);
  spec.materials = materialsFor(o);
  spec.mu_s = o.mu_s;
  spec.mu_r = o.mu_r;
  spec.seed = o.seed;
  spec.tilt_rate_deg_s = o.tilt_rate_deg_s;
  spec.start_deg = o.start_deg;
  spec.h = o.hOr(2e-3);
  spec.slip_window_s = o.slip_window_s;
  if (o.iterations > 0) spec.iterations = o.iterations;
  spec.inside = o.rig_inside;
  spec.compartment_height = o.rig_height;
  spec.threads = o.threads;
  spec.impact_onset_only = o.impact_onset;
  spec.progress = [&spec](const char* phase, double angle, double slide, const StepStats& st) {
    const std::string p(phase);
    if (p == "tilt")
      std::fprintf(stderr, "berm_sim: tilt-box: %.2f deg, slide %.2f mm, %u contacts (%u beyond the colours), "
                   "%d sweeps, residual %.2g m/s\n",
                   angle, 1e3 * slide, st.solve.sphere_contacts, st.solve.serial_sphere_contacts, st.solve.iterations,
                   st.solve.residual);
    else if (p == "rest" && slide > 0.0)  // slide: the time at rest so far
      std::fprintf(stderr, "berm_sim: tilt-box: rest %.2f s (%g-%g s, until settled), %u contacts (%u beyond the "
                   "colours), %d sweeps, kinetic energy %.3g J\n",
                   slide, spec.rest_min_s, spec.rest_max_s, st.solve.sphere_contacts, st.solve.serial_sphere_contacts,
                   st.solve.iterations, st.kinetic_energy);
    else
      std::fprintf(stderr, "berm_sim: tilt-box: %s\n", phase);
  };
  FillProgressPrinter fill_printer("berm_sim: tilt-box");
  spec.fill_progress = std::ref(fill_printer);
  std::fprintf(stderr, "berm_sim: tilt-box: mu_s %g, mu_r %g, PSD x %g, %g deg/s, h = %g s, %d thread(s)\n",
               spec.mu_s, spec.mu_r, spec.psd_scale, spec.tilt_rate_deg_s, spec.h, o.threads);
  const TiltBoxResult r = runTiltBox(spec);
  const std::optional<bool> band = passes(r, spec.mu_s, spec.mu_r);
  Json j{{"validation", "tilt-box"},
         {"tilt_deg", fx(r.tilt_deg, 2)},
         {"onset_deg", fx(r.onset_deg, 2)},
         {"slid", r.slid},
         {"mu_s", sg(spec.mu_s)},
         {"mu_r", sg(spec.mu_r)},
         {"psd_scale", sg(spec.psd_scale)},
         {"seed", spec.seed},
         {"particles", r.particles},
         {"particles_upper", r.particles_upper},
         {"unplaced", r.unplaced},
         {"packing_fraction", fx(r.packing_fraction, 4)},
         {"rock_mass_kg", fx(r.rock_mass_kg, 1)},
         {"frame_mass_kg", fx(r.frame_mass_kg, 1)},
         {"rig_inside_m", sg(spec.inside)},
         {"rig_height_m", sg(spec.compartment_height)},
         {"psd", spec.psd.name},
         {"d_min_m", fx(r.d_min_m, 4)},
         {"d_max_m", fx(r.d_max_m, 4)},
         {"max_lift_m", fx(r.max_lift_m, 4)},
         {"tilt_rate_deg_s", sg(spec.tilt_rate_deg_s)},
         {"start_deg", sg(spec.start_deg)},
         {"slip_window_s", sg(spec.slip_window_s)},
         // null: no slip, or no slip window; the total slide never passed 10 mm
         {"creep_m", r.slid && spec.slip_window_s > 0.0 ? fx(r.creep_m, 4) : Json(nullptr)},
         {"slide_deg", r.slide_deg > 0.0 ? fx(r.slide_deg, 2) : Json(nullptr)},
         {"slide_threshold_m", sg(spec.slide_threshold_m)},
         {"iterations", spec.iterations},
         {"mean_iterations", fx(r.mean_iterations, 1)},
         {"impacts", spec.impact_onset_only ? "onset" : "all"},
         {"steps", r.steps},
         {"h_s", sg(spec.h)},
         {"threads", o.threads},
         {"wall_s", fx(r.wall_s, 1)},
         {"target_deg", Json::array({pass_bands::kTiltDeg.lo, pass_bands::kTiltDeg.hi})},
         {"pass", band ? Json(*band) : Json(nullptr)}};
  emit(std::move(j));
  // Other friction pairs are a parameter study, not a check: only a rig that
  // never slid fails them.
  return band ? *band : r.slid;
}

/// `validate all`: every validation, then the Markdown report.
int validateAll(Options o) {
  makeDirectories(o.report_dir);
  o.samples = true;
  std::string settings;
  if (o.quick) {
    settings = "Quick suite (--quick): the truck validations as in the full suite; berm-relax on a 3 m Tri H = 2 m "
               "segment at the full PSD; the tilt box on the reduced rig of the CI test (0.36 m, 0.1 m compartments, "
               "25-35 mm rock, 4 deg/s: a trend check, the 39-43 deg band applies to the full rig); the back analysis "
               "on a 10 m berm at the coarse resolution.";
  } else {
    settings = "Full suite: every validation at its default settings.";
  }
  char threads[64];
  std::snprintf(threads, sizeof threads, " %d solver thread(s).", o.threads);
  settings += threads;
  const auto t0 = std::chrono::steady_clock::now();
  Emitted emit;
  bool pass = true;
  pass = printTruckStatic(o, emit) && pass;
  pass = printCoastDown(o, emit) && pass;
  pass = printSuspensionDrop(o, emit) && pass;
  pass = printStraightLine(o, emit) && pass;
  {
    Options b = o;
    if (o.quick && !o.length_set) b.length_m = 3.0;
    pass = printBermRelax(b, emit) && pass;
  }
  {
    Options t = o;
    if (o.quick) {
      t.psd_file = packageFile("config/psd/narrow_25_35mm.yaml", "the narrow test PSD");
      t.psd_scale = 1.0;
      t.rig_inside = 0.36;
      t.rig_height = 0.1;
      t.tilt_rate_deg_s = 4.0;
    }
    pass = printTiltBox(t, emit) && pass;
  }
  {
    Options b = o;
    if (o.quick && !o.length_set) {
      b.length_m = 10.0;
      b.length_set = true;
    }
    pass = printBackAnalysis(b, emit) && pass;
  }
  char took[64];
  std::snprintf(took, sizeof took, " Took %.0f s of wall time.",
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  const bool report_pass = writeValidationReport(o.report_dir, emit.lines, settings + took);
  std::fprintf(stderr, "berm_sim: validate all: report %s/report.md\n", o.report_dir.c_str());
  return pass && report_pass ? 0 : 1;
}

/// Sets one validate option from its name (without dashes; '_' or '-') and
/// text, from --file or the command line.
void setValidateOption(Options& o, const std::string& name, const std::string& v) {
  const std::string n = cli::optionName(name);
  const std::string a = "--" + n;
  auto number = [&]() { return parseNumber(a, v.c_str()); };
  if (n == "config") {
    o.config = v;
  } else if (n == "threads") {
    const double t = number();
    if (t < 1 || t > 256 || t != std::floor(t)) usageError("--threads must be an integer in 1-256");
    o.threads = static_cast<int>(t);
  } else if (n == "h") {
    o.h = number();
    if (!(o.h > 0 && o.h <= 0.01)) usageError("--h must be in (0, 0.01] s");
  } else if (n == "speed") {
    o.speed_kmh = number();
    if (!(o.speed_kmh > 0 && o.speed_kmh <= 100)) usageError("--speed must be in (0, 100] km/h");
  } else if (n == "duration") {
    o.duration_s = number();
    if (!(o.duration_s >= 1 && o.duration_s <= 600)) usageError("--duration must be in [1, 600] s");
  } else if (n == "samples") {
    o.samples = cli::parseBool(name, v, kUsage);
  } else if (n == "seed") {
    o.seed = cli::parseSeed(a, v, kUsage);
  } else if (n == "psd") {
    o.psd_file = v;
  } else if (n == "psd-scale") {
    o.psd_scale = number();
    if (!(o.psd_scale > 0 && o.psd_scale <= 4)) usageError("--psd-scale must be in (0, 4]");
  } else if (n == "materials") {
    o.materials_file = v;
  } else if (n == "geometry") {
    o.geometry = v;
    if (o.geometry != "Tri" && o.geometry != "Tra1" && o.geometry != "Tra2" && o.geometry != "BackAnalysis")
      usageError("--geometry must be Tri, Tra1, Tra2 or BackAnalysis");
  } else if (n == "height") {
    o.height_m = number();
    if (!(o.height_m > 0 && o.height_m <= 10)) usageError("--height must be in (0, 10] m");
  } else if (n == "length") {
    o.length_m = number();
    o.length_set = true;
    if (!(o.length_m > 0 && o.length_m <= 200)) usageError("--length must be in (0, 200] m");
  } else if (n == "save") {
    o.save_file = v;
  } else if (n == "berm-file") {
    o.berm_file = v;
  } else if (n == "impact-joints") {
    if (v != "free" && v != "held") usageError("--impact-joints must be free or held, got '" + v + "'");
    o.impact_held = v == "held";
  } else if (n == "impact-velocity") {
    o.impact_velocity = number();
    if (!(o.impact_velocity >= 0 && o.impact_velocity <= 1e9)) usageError("--impact-velocity must be in [0, 1e9] m/s");
  } else if (n == "impacts") {
    if (v != "all" && v != "onset") usageError("--impacts must be all or onset, got '" + v + "'");
    o.impact_onset = v == "onset";
  } else if (n == "impact-substages") {
    const double k = number();
    if (!(k >= 1 && k <= 64 && k == std::floor(k))) usageError("--impact-substages must be an integer in [1, 64]");
    o.impact_substages = static_cast<int>(k);
  } else if (n == "active-set") {
    o.active_set = number();
    try {
      checkRunParam(RunParam::active_set, o.active_set, Spelling::Cli);  // the run's row (run_parameters.h)
    } catch (const std::invalid_argument& e) {
      usageError(e.what());
    }
  } else if (n == "mu-s") {
    o.mu_s = number();
    if (!(o.mu_s >= 0 && o.mu_s <= 2)) usageError("--mu-s must be in [0, 2]");
  } else if (n == "mu-r") {
    o.mu_r = number();
    if (!(o.mu_r >= 0 && o.mu_r <= 1)) usageError("--mu-r must be in [0, 1]");
  } else if (n == "tilt-rate") {
    o.tilt_rate_deg_s = number();
    if (!(o.tilt_rate_deg_s > 0 && o.tilt_rate_deg_s <= 30)) usageError("--tilt-rate must be in (0, 30] deg/s");
  } else if (n == "iterations") {
    const double x = number();
    if (x < 1 || x > 10000 || x != std::floor(x)) usageError("--iterations must be an integer in [1, 10000]");
    o.iterations = static_cast<int>(x);
  } else if (n == "rig-inside") {
    o.rig_inside = number();
    if (!(o.rig_inside >= 0.1 && o.rig_inside <= 5)) usageError("--rig-inside must be in [0.1, 5] m");
  } else if (n == "rig-height") {
    o.rig_height = number();
    if (!(o.rig_height >= 0.02 && o.rig_height <= 2)) usageError("--rig-height must be in [0.02, 2] m");
  } else if (n == "report") {
    o.report_dir = v;
  } else if (n == "quick") {
    o.quick = cli::parseBool(name, v, kUsage);
  } else if (n == "slip-window") {
    o.slip_window_s = number();
    if (!(o.slip_window_s >= 0 && o.slip_window_s <= 10)) usageError("--slip-window must be in [0, 10] s");
  } else if (n == "start-deg") {
    o.start_deg = number();
    if (!(o.start_deg >= 0 && o.start_deg < 70)) usageError("--start-deg must be in [0, 70) deg");
  } else {
    usageError("unknown option '--" + name + "'");
  }
}

/// A validation named on the command line.
void addValidation(Options& o, const std::string& a) {
  if (!a.empty() && a[0] == '-') {
    usageError("unknown option '" + a + "'");
  } else if (a == "all") {
    o.all = true;
  } else if (a == "truck-static" || a == "coast-down" || a == "suspension-drop" || a == "straight-line" ||
             a == "berm-relax" || a == "tilt-box" || a == "back-analysis") {
    o.names.push_back(a);
  } else {
    usageError("unknown validation '" + a +
               "' (truck-static, coast-down, suspension-drop, straight-line, berm-relax, tilt-box, back-analysis, all)");
  }
}

int validate(int argc, char** argv) {
  Options o;
  if (!cli::parseOptions(
          argc, argv, kUsage, {"samples", "quick"},
          [&](const std::string& n, const std::string& v) { setValidateOption(o, n, v); },
          [&](const std::string& a) { addValidation(o, a); }))
    return 0;
  // Checked before any validation runs, so a long `all` does not stop late.
  if (o.slip_window_s > 0.0 && o.slip_window_s < o.hOr(2e-3))
    usageError("--slip-window must be 0 or at least the tilt box's time step (--h, default 0.002 s)");
  // Output paths too, not after hours of checks.
  if (!o.save_file.empty()) cli::requireWritableFile("--save", o.save_file, kUsage);
  if (o.all) cli::requireWritableFolder("--report", o.report_dir, kUsage);
  if (o.all) return validateAll(o);
  if (o.names.empty()) o.names = {"truck-static", "coast-down", "suspension-drop", "straight-line"};
  Emitted emit;
  bool pass = true;
  for (const std::string& n : o.names) {
    if (n == "truck-static") pass = printTruckStatic(o, emit) && pass;
    if (n == "coast-down") pass = printCoastDown(o, emit) && pass;
    if (n == "suspension-drop") pass = printSuspensionDrop(o, emit) && pass;
    if (n == "straight-line") pass = printStraightLine(o, emit) && pass;
    if (n == "berm-relax") pass = printBermRelax(o, emit) && pass;
    if (n == "tilt-box") pass = printTiltBox(o, emit) && pass;
    if (n == "back-analysis") pass = printBackAnalysis(o, emit) && pass;
  }
  return pass ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  berm_sim::passiveOmpWait(argv);  // may re-exec: first
  if (argc < 2) usageError("missing command");
  const std::string cmd = argv[1];
  try {
    if (cmd == "validate") return validate(argc, argv);
    if (cmd == "run") return runCommand(argc, argv);
    if (cmd == "sweep") return sweepCommand(argc, argv);
    if (cmd == "sweep-task") return sweepTaskCommand(argc, argv);
    if (cmd == "help-params") return helpParamsCommand(argc, argv);
#ifdef BERM_SIM_WITH_ROSBAG
    if (cmd == "render-bag") return renderBagCommand(argc, argv);
#else
    if (cmd == "render-bag") usageError("render-bag needs a build with catkin (rosbag)");
#endif
    if (cmd == "-h" || cmd == "--help" || cmd == "help") {
      std::fputs(kUsage, stdout);
      return 0;
    }
    usageError("unknown command '" + cmd + "' (validate, run, sweep, sweep-task, render-bag, help-params)");
  } catch (const berm_sim::AssetError& e) {
    std::fprintf(stderr, "berm_sim: %s\n", e.what());
    return 3;
  } catch (const berm_sim::NumericalBlowUp& e) {
    std::fprintf(stderr, "berm_sim: %s\n", e.what());
    return 3;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "berm_sim: error: %s\n", e.what());
    return 3;
  }
}
