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
#include <cstdarg>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

#include "berm_sim/assets/asset_error.h"
#include "berm_sim/assets/berm_file.h"
#include "berm_sim/assets/json_string.h"
#include "berm_sim/assets/materials_config.h"
#include "berm_sim/assets/output_files.h"
#include "berm_sim/assets/psd.h"
#include "berm_sim/study/berm.h"
#include "berm_sim/study/fill_progress.h"
#include "berm_sim/study/package_files.h"
#include "berm_sim/study/pass_bands.h"
#include "berm_sim/study/scenario.h"
#include "berm_sim/study/tilt_box.h"
#include "berm_sim/study/truck_validation.h"
#include "cli.h"
#include "validation_report.h"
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
    "  --seed N       berm-relax, tilt-box: sampling and insertion seed, an integer\n"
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
    "  --mu-s X       tilt-box: rock-rock surface friction (default 0.5)\n"
    "  --mu-r X       tilt-box: rock-rock rolling resistance (default 0.2)\n"
    "  --tilt-rate D  tilt-box: tilt rate (default 2 deg/s)\n"
    "  --start-deg D  tilt-box: angle the rig is set to before tilting (default 0)\n"
    "  --slip-window S  tilt-box: slid off at 10 mm within the last S seconds instead\n"
    "                 of 10 mm in all (default 0: in all; S from --h to 10)\n"
    "  --iterations N berm-relax, tilt-box: PGS sweeps per step, at most (default 50)\n"
    "  --rig-inside M tilt-box: inside width of the compartments (default 0.72)\n"
    "  --rig-height M tilt-box: height of each compartment (default 0.2)\n"
    "  --report DIR   all: the report folder (default validation)\n"
    "  --quick        all: the reduced suite\n"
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

// The JSON of the validation being run: out() appends, emit() prints it on
// stdout (one line) and keeps it for the `validate all` report.
std::string g_json;
std::vector<std::string> g_emitted;

void out(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
void out(const char* fmt, ...) {
  char buf[4096];
  va_list ap;
  va_start(ap, fmt);
  const int n = std::vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  if (n < static_cast<int>(sizeof buf)) {
    g_json += buf;
    return;
  }
  std::string big(static_cast<std::size_t>(n) + 1, '\0');
  va_start(ap, fmt);
  std::vsnprintf(&big[0], big.size(), fmt, ap);
  va_end(ap);
  big.pop_back();
  g_json += big;
}

void emit() {
  std::fputs(g_json.c_str(), stdout);
  std::fflush(stdout);
  while (!g_json.empty() && g_json.back() == '\n') g_json.pop_back();
  g_emitted.push_back(g_json);
  g_json.clear();
}

bool printTruckStatic(const Options& o) {
  std::fprintf(stderr, "berm_sim: truck-static: settling the empty and the loaded truck (6 s + 2 s averaging each)\n");
  TruckStaticOptions so;
  so.config_file = o.config;
  so.h = o.hOr(1e-3);
  so.threads = o.threads;
  const std::vector<AxleLoads> loads = runTruckStatic(so);
  bool pass = true;
  out("{\"validation\": \"truck-static\", \"states\": {");
  for (std::size_t i = 0; i < loads.size(); ++i) {
    const AxleLoads& a = loads[i];
    const double table_pct = 100.0 * a.table_front_kN / (a.table_front_kN + a.table_rear_kN);
    const double ef = a.front_kN / a.table_front_kN - 1.0, er = a.rear_kN / a.table_rear_kN - 1.0;
    const bool ok = passes(a);
    pass = pass && ok;
    out(
        "%s\"%s\": {\"front_kN\": %.1f, \"rear_kN\": %.1f, \"total_kN\": %.1f, \"front_pct\": %.2f, "
        "\"weight_kN\": %.1f, \"table5_front_kN\": %.0f, \"table5_rear_kN\": %.0f, \"table5_front_pct\": %.2f, "
        "\"front_error_pct\": %.2f, \"rear_error_pct\": %.2f, \"max_speed_m_s\": %.2g, \"pass\": %s}",
        i ? ", " : "", a.state.c_str(), a.front_kN, a.rear_kN, a.total_kN, a.front_pct, a.weight_kN,
        a.table_front_kN, a.table_rear_kN, table_pct, 100 * ef, 100 * er, a.max_speed_m_s, ok ? "true" : "false");
  }
  out("}, \"h_s\": %g, \"pass\": %s}\n", o.hOr(1e-3), pass ? "true" : "false");
  emit();
  return pass;
}

bool printSuspensionDrop(const Options& o) {
  std::fprintf(stderr, "berm_sim: suspension-drop: loaded truck, 0.2 m drop, 6 s recorded\n");
  BounceOptions bo;
  bo.config_file = o.config;
  bo.h = o.hOr(1e-3);
  bo.threads = o.threads;
  const BounceResult r = runBounceTest(bo);
  const double ratio = r.f_measured_hz / r.f_heave_2dof_hz;
  const bool pass = passes(r);
  out(
      "{\"validation\": \"suspension-drop\", \"state\": \"%s\", \"drop_m\": %.2f, \"sprung_mass_t\": %.1f, "
      "\"k_total_N_m\": %.4g, \"f_heave_1dof_hz\": %.4f, \"f_heave_2dof_hz\": %.4f, \"f_measured_hz\": %.4f, "
      "\"ratio\": %.4f, \"damping_ratio_measured\": %.3f, \"max_drop_m\": %.3f, \"h_s\": %g, \"pass\": %s}\n",
      r.state.c_str(), bo.drop_height, r.sprung_mass_kg / 1e3, r.k_total, r.f_heave_1dof_hz, r.f_heave_2dof_hz,
      r.f_measured_hz, ratio, r.damping_ratio_measured, r.max_drop_m, o.hOr(1e-3), pass ? "true" : "false");
  emit();
  return pass;
}

bool printStraightLine(const Options& o) {
  std::fprintf(stderr, "berm_sim: straight-line: loaded truck, 60 km/h, 100 m\n");
  StraightLineOptions so;
  so.config_file = o.config;
  so.h = o.hOr(1e-3);
  so.threads = o.threads;
  const StraightLineResult r = runStraightLine(so);
  const bool pass = passes(r, so.distance_m);
  out(
      "{\"validation\": \"straight-line\", \"state\": \"%s\", \"initial_speed_kmh\": %.2f, \"final_speed_kmh\": %.2f, "
      "\"distance_m\": %.2f, \"duration_s\": %.3f, \"max_heading_change_deg\": %.4f, \"max_lateral_drift_m\": %.4f, "
      "\"joint_error_first_m\": %.3g, \"joint_error_last_m\": %.3g, \"joint_angle_first_rad\": %.3g, "
      "\"joint_angle_last_rad\": %.3g, \"h_s\": %g, \"pass\": %s}\n",
      r.state.c_str(), 3.6 * r.initial_speed_m_s, 3.6 * r.final_speed_m_s, r.distance_m, r.duration_s,
      r.max_heading_change_deg, r.max_lateral_drift_m, r.joint_pos_first_m, r.joint_pos_last_m,
      r.joint_ang_first_rad, r.joint_ang_last_rad, o.hOr(1e-3), pass ? "true" : "false");
  emit();
  return pass;
}

bool printCoastDown(const Options& o) {
  std::fprintf(stderr, "berm_sim: coast-down: loaded truck, %.1f km/h, %.1f s\n", o.speed_kmh, o.duration_s);
  CoastDownOptions co;
  co.config_file = o.config;
  co.h = o.hOr(1e-3);
  co.threads = o.threads;
  co.speed_kmh = o.speed_kmh;
  co.duration_s = o.duration_s;
  const CoastDownResult r = runCoastDown(co);
  const bool pass = passes(r);
  out(
      "{\"validation\": \"coast-down\", \"state\": \"%s\", \"release_speed_kmh\": %.2f, \"initial_speed_kmh\": %.2f, \"final_speed_kmh\": %.2f, "
      "\"duration_s\": %g, \"deceleration_m_s2\": %.5f, \"rolling_resistance_pct\": %.3f, \"r2\": %.5f, "
      "\"distance_m\": %.1f, \"max_heading_change_deg\": %.3f, \"h_s\": %g, \"pass\": %s",
      r.state.c_str(), 3.6 * r.release_speed_m_s, 3.6 * r.initial_speed_m_s, 3.6 * r.final_speed_m_s, r.duration_s, r.deceleration_m_s2,
      r.rolling_resistance_pct, r.r2, r.distance_m, r.max_heading_change_deg, o.hOr(1e-3), pass ? "true" : "false");
  if (o.samples) {
    out(", \"t_s\": [");
    for (std::size_t i = 0; i < r.t.size(); ++i) out("%s%.2f", i ? ", " : "", r.t[i]);
    out("], \"speed_m_s\": [");
    for (std::size_t i = 0; i < r.v.size(); ++i) out("%s%.5f", i ? ", " : "", r.v[i]);
    out("]");
  }
  out("}\n");
  emit();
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

bool printBermRelax(const Options& o) {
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
  if (!o.save_file.empty()) {
    BermState st;
    st.params = bermParams(spec, world.settings());
    st.particles = world.particles();
    st.materials = bermMaterialNames(world.materials());
    saveBermState(o.save_file, st);
    std::fprintf(stderr, "berm_sim: berm-relax: saved %s\n", o.save_file.c_str());
  }
  const bool pass = back_analysis || passes(b);
  out(
      "{\"validation\": \"berm-relax\", \"geometry\": \"%s\", \"height_m\": %g, \"top_width_m\": %g, "
      "\"length_m\": %g, \"mould_batter_deg\": %g, \"psd_scale\": %g, \"seed\": %llu, \"particles\": %zu, "
      "\"unplaced\": %zu, \"removed_above_crest\": %zu, \"packing_fraction\": %.4f, \"crest_height_m\": %.3f, "
      "\"base_width_m\": %.3f, \"batter_deg_left\": %.2f, \"batter_deg_right\": %.2f, \"fill_s\": %.2f, "
      "\"relax_s\": %.2f, \"relax_settled\": %s, \"relax_exclude_fraction\": %g, \"ke_threshold_j\": %.3g, \"relax_ke_threshold_j\": %.3g, \"final_ke_criterion_j\": %.3g, "
      "\"final_ke_per_particle_j\": %.3g, \"ravelling\": %zu, \"final_max_speed_m_s\": %.3g, \"h_s\": %g, "
      "\"threads\": %d, \"wall_s\": %.1f, \"target_deg\": [%g, %g], \"pass\": %s}\n",
      spec.geometry.type.c_str(), spec.geometry.height, spec.geometry.top_width, spec.geometry.length,
      spec.geometry.batter_deg, scale, (unsigned long long)spec.seed, b.particles, b.unplaced,
      b.removed_above_crest, b.packing_fraction, b.crest_height_m, b.base_width_m, b.batter_deg_left,
      b.batter_deg_right, b.fill_s, b.relax_s, b.relax_settled ? "true" : "false", spec.relax_exclude_fraction,
      b.ke_threshold_j_per_particle, b.relax_ke_threshold_j,
      b.final_ke_criterion_j, b.final_ke_per_particle_j, b.ravelling, b.final_max_speed_m_s, settings.h, o.threads,
      b.wall_s, pass_bands::kBatterDeg.lo, pass_bands::kBatterDeg.hi,
      back_analysis ? "null" : pass ? "true" : "false");
  emit();
  return pass;
}

bool printBackAnalysis(const Options& o) {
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
  s.max_time_s = 6.0;
  s.h = o.hOr(1e-3);
  if (o.iterations > 0) s.iterations = o.iterations;
  std::fprintf(stderr, "berm_sim: back-analysis: reversing at 11.5 km/h into the 1.8 m trapezium (%g m long), PSD x %g\n",
               s.berm.length, s.psd_scale);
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
  out(
      "{\"validation\": \"back-analysis\", \"climb_m_left\": %.3f, \"climb_m_right\": %.3f, \"disp_m_left\": %.3f, "
      "\"disp_m_right\": %.3f, \"resolution\": \"%s\", \"psd_scale\": %g, \"particles\": %zu, \"length_m\": %g, "
      "\"measured\": {\"climb_m_left\": 0.70, \"climb_m_right\": 0.57, \"disp_m_left\": 1.64, \"disp_m_right\": 2.03}, "
      "\"study_model\": {\"climb_m\": 0.54, \"disp_m\": 1.6}, \"stopped\": %s, \"end_reason\": \"%s\", "
      "\"first_contact_t_s\": %.3f, \"h_s\": %g, \"iterations\": %d, \"impact_joints\": \"%s\", \"seed\": %llu, "
      "\"mean_sweeps\": %.2f, \"max_residual_during_impact\": %.3g, \"stop_time_s\": %.3f, "
      "\"pass_band\": {\"climb_m\": [%g, %g], \"disp_m\": [%g, %g]}, \"pass\": %s, \"wall_s\": %.1f}\n",
      l.climb_m, rt.climb_m, l.disp_m, rt.disp_m, r.resolution.c_str(), r.psd_scale, r.particles, r.length_m,
      r.stopped ? "true" : "false", r.end_reason.c_str(), r.first_contact_t, s.h, s.iterations,
      s.impact_holds_compliant ? "held" : "free", static_cast<unsigned long long>(s.seed), r.mean_sweeps,
      r.max_residual_impact, r.stop_time_s, pass_bands::kClimbM.lo,
      pass_bands::kClimbM.hi, pass_bands::kDispM.lo, pass_bands::kDispM.hi, pass ? "true" : "false", r.wall_s);
  emit();
  return pass;
}

bool printTiltBox(const Options& o) {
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
  // null: the total slide never passed 10 mm; no slip, or no slip window
  char slide_deg[32] = "null", creep_m[32] = "null";
  if (r.slide_deg > 0.0) std::snprintf(slide_deg, sizeof slide_deg, "%.2f", r.slide_deg);
  if (r.slid && spec.slip_window_s > 0.0) std::snprintf(creep_m, sizeof creep_m, "%.4f", r.creep_m);
  const std::optional<bool> band = passes(r, spec.mu_s, spec.mu_r);
  out(
      "{\"validation\": \"tilt-box\", \"tilt_deg\": %.2f, \"onset_deg\": %.2f, \"slid\": %s, \"mu_s\": %g, "
      "\"mu_r\": %g, \"psd_scale\": %g, \"seed\": %llu, \"particles\": %zu, \"particles_upper\": %zu, "
      "\"unplaced\": %zu, \"packing_fraction\": %.4f, \"rock_mass_kg\": %.1f, \"frame_mass_kg\": %.1f, "
      "\"rig_inside_m\": %g, \"rig_height_m\": %g, \"psd\": %s, \"d_min_m\": %.4f, \"d_max_m\": %.4f, \"max_lift_m\": %.4f, \"tilt_rate_deg_s\": %g, \"start_deg\": %g, "
      "\"slip_window_s\": %g, \"creep_m\": %s, \"slide_deg\": %s, "
      "\"slide_threshold_m\": %g, \"iterations\": %d, \"mean_iterations\": %.1f, \"steps\": %llu, \"h_s\": %g, \"threads\": %d, "
      "\"wall_s\": %.1f, \"target_deg\": [%g, %g], \"pass\": %s}\n",
      r.tilt_deg, r.onset_deg, r.slid ? "true" : "false", spec.mu_s, spec.mu_r, spec.psd_scale,
      (unsigned long long)spec.seed, r.particles, r.particles_upper, r.unplaced, r.packing_fraction,
      r.rock_mass_kg, r.frame_mass_kg, spec.inside, spec.compartment_height, jsonString(spec.psd.name).c_str(), r.d_min_m, r.d_max_m, r.max_lift_m, spec.tilt_rate_deg_s, spec.start_deg,
      spec.slip_window_s, creep_m, slide_deg,
      spec.slide_threshold_m, spec.iterations, r.mean_iterations, (unsigned long long)r.steps, spec.h, o.threads, r.wall_s,
      pass_bands::kTiltDeg.lo, pass_bands::kTiltDeg.hi, band ? (*band ? "true" : "false") : "null");
  emit();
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
  bool pass = true;
  pass = printTruckStatic(o) && pass;
  pass = printCoastDown(o) && pass;
  pass = printSuspensionDrop(o) && pass;
  pass = printStraightLine(o) && pass;
  {
    Options b = o;
    if (o.quick && !o.length_set) b.length_m = 3.0;
    pass = printBermRelax(b) && pass;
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
    pass = printTiltBox(t) && pass;
  }
  {
    Options b = o;
    if (o.quick && !o.length_set) {
      b.length_m = 10.0;
      b.length_set = true;
    }
    pass = printBackAnalysis(b) && pass;
  }
  char took[64];
  std::snprintf(took, sizeof took, " Took %.0f s of wall time.",
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  const bool report_pass = writeValidationReport(o.report_dir, g_emitted, settings + took);
  std::fprintf(stderr, "berm_sim: validate all: report %s/report.md\n", o.report_dir.c_str());
  return pass && report_pass ? 0 : 1;
}

int validate(int argc, char** argv) {
  Options o;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> const char* {
      if (i + 1 >= argc) usageError(a + " needs a value");
      return argv[++i];
    };
    if (a == "-h" || a == "--help") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (a == "--config") {
      o.config = value();
    } else if (a == "--threads") {
      const double t = parseNumber(a, value());
      if (t < 1 || t > 256 || t != std::floor(t)) usageError("--threads must be an integer in 1-256");
      o.threads = static_cast<int>(t);
    } else if (a == "--h") {
      o.h = parseNumber(a, value());
      if (!(o.h > 0 && o.h <= 0.01)) usageError("--h must be in (0, 0.01] s");
    } else if (a == "--speed") {
      o.speed_kmh = parseNumber(a, value());
      if (!(o.speed_kmh > 0 && o.speed_kmh <= 100)) usageError("--speed must be in (0, 100] km/h");
    } else if (a == "--duration") {
      o.duration_s = parseNumber(a, value());
      if (!(o.duration_s >= 1 && o.duration_s <= 600)) usageError("--duration must be in [1, 600] s");
    } else if (a == "--samples") {
      o.samples = true;
    } else if (a == "--seed") {
      o.seed = cli::parseSeed(a, value(), kUsage);
    } else if (a == "--psd") {
      o.psd_file = value();
    } else if (a == "--psd-scale") {
      o.psd_scale = parseNumber(a, value());
      if (!(o.psd_scale > 0 && o.psd_scale <= 4)) usageError("--psd-scale must be in (0, 4]");
    } else if (a == "--materials") {
      o.materials_file = value();
    } else if (a == "--geometry") {
      o.geometry = value();
      if (o.geometry != "Tri" && o.geometry != "Tra1" && o.geometry != "Tra2" && o.geometry != "BackAnalysis")
        usageError("--geometry must be Tri, Tra1, Tra2 or BackAnalysis");
    } else if (a == "--height") {
      o.height_m = parseNumber(a, value());
      if (!(o.height_m > 0 && o.height_m <= 10)) usageError("--height must be in (0, 10] m");
    } else if (a == "--length") {
      o.length_m = parseNumber(a, value());
      o.length_set = true;
      if (!(o.length_m > 0 && o.length_m <= 200)) usageError("--length must be in (0, 200] m");
    } else if (a == "--save") {
      o.save_file = value();
    } else if (a == "--berm-file") {
      o.berm_file = value();
    } else if (a == "--impact-joints") {
      const std::string v = value();
      if (v != "free" && v != "held") usageError("--impact-joints must be free or held, got '" + v + "'");
      o.impact_held = v == "held";
    } else if (a == "--mu-s") {
      o.mu_s = parseNumber(a, value());
      if (!(o.mu_s >= 0 && o.mu_s <= 2)) usageError("--mu-s must be in [0, 2]");
    } else if (a == "--mu-r") {
      o.mu_r = parseNumber(a, value());
      if (!(o.mu_r >= 0 && o.mu_r <= 1)) usageError("--mu-r must be in [0, 1]");
    } else if (a == "--tilt-rate") {
      o.tilt_rate_deg_s = parseNumber(a, value());
      if (!(o.tilt_rate_deg_s > 0 && o.tilt_rate_deg_s <= 30)) usageError("--tilt-rate must be in (0, 30] deg/s");
    } else if (a == "--iterations") {
      const double v = parseNumber(a, value());
      if (v < 1 || v > 10000 || v != std::floor(v)) usageError("--iterations must be an integer in [1, 10000]");
      o.iterations = static_cast<int>(v);
    } else if (a == "--rig-inside") {
      o.rig_inside = parseNumber(a, value());
      if (!(o.rig_inside >= 0.1 && o.rig_inside <= 5)) usageError("--rig-inside must be in [0.1, 5] m");
    } else if (a == "--rig-height") {
      o.rig_height = parseNumber(a, value());
      if (!(o.rig_height >= 0.02 && o.rig_height <= 2)) usageError("--rig-height must be in [0.02, 2] m");
    } else if (a == "--report") {
      o.report_dir = value();
    } else if (a == "--quick") {
      o.quick = true;
    } else if (a == "--slip-window") {
      o.slip_window_s = parseNumber(a, value());
      if (!(o.slip_window_s >= 0 && o.slip_window_s <= 10)) usageError("--slip-window must be in [0, 10] s");
    } else if (a == "--start-deg") {
      o.start_deg = parseNumber(a, value());
      if (!(o.start_deg >= 0 && o.start_deg < 70)) usageError("--start-deg must be in [0, 70) deg");
    } else if (!a.empty() && a[0] == '-') {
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
  // Checked before any validation runs, so a long `all` does not stop late.
  if (o.slip_window_s > 0.0 && o.slip_window_s < o.hOr(2e-3))
    usageError("--slip-window must be 0 or at least the tilt box's time step (--h, default 0.002 s)");
  // Output paths too, not after hours of checks.
  if (!o.save_file.empty()) cli::requireWritableFile("--save", o.save_file, kUsage);
  if (o.all) cli::requireWritableFolder("--report", o.report_dir, kUsage);
  if (o.all) return validateAll(o);
  if (o.names.empty()) o.names = {"truck-static", "coast-down", "suspension-drop", "straight-line"};
  bool pass = true;
  for (const std::string& n : o.names) {
    if (n == "truck-static") pass = printTruckStatic(o) && pass;
    if (n == "coast-down") pass = printCoastDown(o) && pass;
    if (n == "suspension-drop") pass = printSuspensionDrop(o) && pass;
    if (n == "straight-line") pass = printStraightLine(o) && pass;
    if (n == "berm-relax") pass = printBermRelax(o) && pass;
    if (n == "tilt-box") pass = printTiltBox(o) && pass;
    if (n == "back-analysis") pass = printBackAnalysis(o) && pass;
  }
  return pass ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) usageError("missing command");
  const std::string cmd = argv[1];
  try {
    if (cmd == "validate") return validate(argc, argv);
    if (cmd == "run") return runCommand(argc, argv);
    if (cmd == "sweep") return sweepCommand(argc, argv);
    if (cmd == "sweep-task") return sweepTaskCommand(argc, argv);
#ifdef BERM_SIM_WITH_ROSBAG
    if (cmd == "render-bag") return renderBagCommand(argc, argv);
#else
    if (cmd == "render-bag") usageError("render-bag needs a build with catkin (rosbag)");
#endif
    if (cmd == "-h" || cmd == "--help" || cmd == "help") {
      std::fputs(kUsage, stdout);
      return 0;
    }
    usageError("unknown command '" + cmd + "' (validate, run, sweep, sweep-task, render-bag)");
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
