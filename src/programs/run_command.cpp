// `berm_sim run`: one truck-berm run (scenario.h). See docs/cli.md.

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <optional>
#include <string>

#include "berm_sim/assets/asset_error.h"
#include "berm_sim/assets/output_files.h"
#include "berm_sim/assets/berm_file.h"
#include "berm_sim/assets/yaml_util.h"
#include "berm_sim/render/run_frames.h"
#include "berm_sim/study/fill_progress.h"
#include "berm_sim/study/run_parameters.h"
#include "berm_sim/study/run_profile.h"
#include "berm_sim/study/scenario.h"
#include "cli.h"
#include "commands.h"

namespace berm_sim {

namespace {

const char* kRunUsageIntro =
    "usage: berm_sim run [options]\n"
    "\n"
    "One run of the loaded CAT 797F against a berm (model.md sections 6 and 7).\n"
    "Writes <out>/result.json and <out>/timeseries.csv and prints a one-line\n"
    "summary (with --json: the result JSON as one line on stdout).\n"
    "\n"
    "Options (the same keys, without the dashes and with _ for -, in --file):\n"
    "  --file FILE        a YAML file of these options; the command line overrides it\n";
// After the run parameters' lines (run_parameters.h: runOptionsHelp()).
const char* kRunUsageRest =
    "  --out DIR          output folder (default runs/<scenario>_<berm>_H<h>_<v>kmh_<res>)\n"
    "  --json             print the result JSON on stdout\n"
    "  --profile          print the wall time by stage of the step (collision, impact\n"
    "                     stage, colouring, warm start, direct solve, PGS sweeps, ...),\n"
    "                     summed and per simulated second, and write <out>/profile.md\n"
    "                     (result.json always has it under \"profile\")\n"
    "  --render           render the run (OSMesa): <out>/frames/frame_NNNNN.png, the key\n"
    "                     frames key_before_contact.png, key_max_climb.png, key_final.png,\n"
    "                     and run.mp4 when ffmpeg is installed\n"
    "  --camera C         side, oblique, top, behind, follow, free (default oblique)\n"
    "  --eye X,Y,Z, --target X,Y,Z  the free camera's position and aim (berm frame, m)\n"
    "  --fov DEG          vertical field of view (default 40)\n"
    "  --samples N        anti-aliasing samples per pixel (default 4; 1: none)\n"
    "  --fps F            frames per simulated second (default 25)\n"
    "  --size WxH         frame size in pixels (default 1280x720)\n"
    "  --colour-by C      particle colours: speed (0-3 m/s), radius, displacement (0-0.5 m)\n"
    "  -h, --help         this text\n"
    "\n"
    "RESOLUTION: the presets against full (docs/fidelity.md, 2026-12-22 and -25).\n"
    "Back analysis (30 m, seed 1), wheel displacement past first contact:\n"
    "  full    1.24 / 1.25 m (left / right; the study's model: 1.6 m)\n"
    "  medium  1.25 / 1.28 m (+0.5 / +2.6 %)\n"
    "  coarse  1.30 / 1.32 m (+4.3 / +5.9 %): within 10 %, so coarse is the default\n"
    "S1 Tri H 2 m, 14 m berm, 15 km/h, means of seeds 1-3 (2026-12-25):\n"
    "  full    stops 0.69 m short of the centreline, wheels 2.57 m past contact;\n"
    "          C1 critical velocity 16.0 km/h\n"
    "  medium  stops 1.37 m short, 1.87 m past contact (-27 %); C1 critical +7 %\n"
    "  coarse  stops 1.62 m short, 1.76 m past contact (-32 %); C1 critical +13 %\n"
    "Near a critical velocity on a steep, ploughed flank (S1), decide on medium or full.\n"
    "\n"
    "Exit status: 0 the run finished (stopped or not), 2 bad usage, 3 a rejected\n"
    "input file or a numerical blow-up. Nothing is written for bad input.\n";

/// The usage text: the run parameters' option lines come from their table.
const char* runUsage() {
  static const std::string text = std::string(kRunUsageIntro) + runOptionsHelp() + kRunUsageRest;
  return text.c_str();
}

[[noreturn]] void usageError(const std::string& msg) { cli::usageError(msg, runUsage()); }

/// The options; the run parameters' defaults are their table's
/// (run_parameters.h), unset is std::nullopt.
struct RunOptions {
  std::string scenario = runDefaultText(RunParam::scenario), berm = runDefaultText(RunParam::berm),
              load = runDefaultText(RunParam::load), resolution = runDefaultText(RunParam::resolution);
  double height = runDefault(RunParam::height), batter = runDefault(RunParam::batter_deg),
         speed = runDefault(RunParam::speed_kmh), skid = runDefault(RunParam::skid_ratio);
  std::optional<double> top_width, length, angle;
  double clearance = runDefault(RunParam::clearance), max_time = runDefault(RunParam::max_time);
  double sleep_speed = runDefault(RunParam::sleep_speed), wake_margin = runDefault(RunParam::wake_margin);
  double h = runDefault(RunParam::h), iterations = runDefault(RunParam::iterations);
  double active_set = runDefault(RunParam::active_set);
  std::string berm_file, save_berm, out, truck_config, impact_joints = runDefaultText(RunParam::impact_joints);
  std::string impacts = runDefaultText(RunParam::impacts);
  std::uint64_t seed = static_cast<std::uint64_t>(runDefault(RunParam::seed));
  double threads = runDefault(RunParam::threads);
  bool fixed_threads = false;
  bool json = false, render = false, profile = false;
  RunRenderOptions ro;
};

/// The option's field, by the run parameter (one of the overloads' kinds).
double* numberField(RunOptions& o, RunParam p) {
  switch (p) {
    case RunParam::height: return &o.height;
    case RunParam::batter_deg: return &o.batter;
    case RunParam::speed_kmh: return &o.speed;
    case RunParam::skid_ratio: return &o.skid;
    case RunParam::clearance: return &o.clearance;
    case RunParam::max_time: return &o.max_time;
    case RunParam::sleep_speed: return &o.sleep_speed;
    case RunParam::wake_margin: return &o.wake_margin;
    case RunParam::h: return &o.h;
    case RunParam::iterations: return &o.iterations;
    case RunParam::active_set: return &o.active_set;
    case RunParam::threads: return &o.threads;
    default: return nullptr;
  }
}

std::optional<double>* unsetField(RunOptions& o, RunParam p) {
  switch (p) {
    case RunParam::top_width: return &o.top_width;
    case RunParam::length: return &o.length;
    case RunParam::angle_deg: return &o.angle;
    default: return nullptr;
  }
}

std::string* textField(RunOptions& o, RunParam p) {
  switch (p) {
    case RunParam::scenario: return &o.scenario;
    case RunParam::berm: return &o.berm;
    case RunParam::load: return &o.load;
    case RunParam::resolution: return &o.resolution;
    case RunParam::berm_file: return &o.berm_file;
    case RunParam::save_berm: return &o.save_berm;
    case RunParam::truck_config: return &o.truck_config;
    case RunParam::impact_joints: return &o.impact_joints;
    case RunParam::impacts: return &o.impacts;
    default: return nullptr;
  }
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

/// Sets a run parameter's option from its text, as its row's kind reads it.
void setParameter(RunOptions& o, const RunParameter& r, const std::string& name, const std::string& v) {
  if (r.kind == ParamKind::Seed) {
    o.seed = cli::parseSeed(r.cli, v, runUsage());
  } else if (r.kind == ParamKind::Flag) {
    o.fixed_threads = cli::parseBool(name, v, runUsage());  // the one flag of the table
  } else if (std::string* t = textField(o, r.id)) {
    *t = r.id == RunParam::berm ? lower(v) : v;  // a scenario is exactly its name (check)
  } else {
    const double x = cli::parseNumber(std::string("--") + name, v, runUsage());
    if (double* f = numberField(o, r.id)) *f = x;
    else *unsetField(o, r.id) = x;
  }
}

/// Sets one option from its name (without dashes, '-' or '_') and text.
void setOption(RunOptions& o, const std::string& name, const std::string& v) {
  auto number = [&]() { return cli::parseNumber("--" + name, v, runUsage()); };
  std::string n = name;
  std::replace(n.begin(), n.end(), '_', '-');
  const RunParameter* r = findRunParameter(n);
  if (r && (r->uses & kUseRun)) setParameter(o, *r, name, v);
  else if (n == "out") o.out = v;
  else if (n == "json") o.json = cli::parseBool(name, v, runUsage());
  else if (n == "render") o.render = cli::parseBool(name, v, runUsage());
  else if (n == "profile") o.profile = cli::parseBool(name, v, runUsage());
  else if (n == "camera") o.ro.camera = v;
  else if (n == "fps") o.ro.fps = number();
  else if (n == "size") {
    int w = 0, h = 0;
    char tail = 0;
    if (std::sscanf(v.c_str(), "%dx%d%c", &w, &h, &tail) != 2) usageError("--size must be WIDTHxHEIGHT, e.g. 1280x720");
    o.ro.width = w;
    o.ro.height = h;
  }
  else if (n == "colour-by" || n == "color-by") o.ro.colour_by = v;
  else if (n == "fov") o.ro.fov_deg = number();
  else if (n == "samples") {
    const double x = number();  // checked before the cast: 1e30 does not fit an int
    if (!(x >= 1 && x <= 16 && x == std::floor(x))) usageError("--samples must be an integer in 1-16");
    o.ro.samples = static_cast<int>(x);
  }
  else if (n == "eye" || n == "target") {
    double x, y, z;
    char tail = 0;
    if (std::sscanf(v.c_str(), "%lf,%lf,%lf%c", &x, &y, &z, &tail) != 3) usageError("--" + n + " must be X,Y,Z");
    (n == "eye" ? o.ro.eye : o.ro.target) = Vec3(x, y, z);
  }
  else usageError("unknown option '--" + name + "'");
}

/// Every run parameter's check (its table row's range or choices).
void checkParameters(RunOptions& o) {
  for (const RunParameter& r : kRunParameters) {
    if (!(r.uses & kUseRun)) continue;
    if (r.kind == ParamKind::Choice) checkRunChoice(r.id, *textField(o, r.id), Spelling::Cli);
    else if (double* f = numberField(o, r.id)) checkRunParam(r.id, *f, Spelling::Cli);
    else if (std::optional<double>* u = unsetField(o, r.id)) checkRunParam(r.id, *u, Spelling::Cli);
  }
  // stat, not open: a FIFO is refused at once.
  if (!o.berm_file.empty()) checkInputFile(RunParam::berm_file, o.berm_file, Spelling::Cli);
}

void check(RunOptions& o) {
  try {
    checkParameters(o);
  } catch (const std::invalid_argument& e) {
    usageError(e.what());
  }
  if (!o.berm_file.empty() && !o.save_berm.empty()) usageError("--save-berm and --berm-file exclude each other");
  try {
    validate(o.ro);
  } catch (const std::invalid_argument& e) {
    usageError(e.what());
  }
}

/// The options from --file and the command line, checked; false for --help.
bool readOptions(int argc, char** argv, RunOptions& o) {
  // A --file is read first, so that the command line overrides it.
  if (!cli::parseOptions(argc, argv, runUsage(), {"json", "render", "profile", "fixed-threads"},
                         [&](const std::string& n, const std::string& v) { setOption(o, n, v); }))
    return false;
  check(o);
  return true;
}

}  // namespace

bool checkRunOptions(int argc, char** argv) {
  RunOptions o;
  return readOptions(argc, argv, o);
}

int runCommand(int argc, char** argv) {
  RunOptions o;
  if (!readOptions(argc, argv, o)) return 0;
  // A berm file's PSD scale, not --resolution, says the run's resolution
  // (the header only: the file is read in full by the run).
  const std::string resolution =
      o.berm_file.empty() ? o.resolution : resolutionLabel(readBermStateHeader(o.berm_file).params.psd_scale);

  ScenarioSpec s = studyScenarioSpec(parseScenario(o.scenario), o.berm, o.height, o.speed, o.resolution, o.length);
  const std::string type = s.berm.type;
  if (o.top_width) s.berm.top_width = *o.top_width;
  s.berm.batter_deg = o.batter;
  s.angle_deg = o.angle;
  s.skid_ratio = o.skid;
  s.load_state = o.load;
  s.berm_file = o.berm_file;
  s.save_berm_file = o.save_berm;
  s.clearance_m = o.clearance;
  s.max_time_s = o.max_time;
  s.sleep_speed = o.sleep_speed;
  s.wake_margin_m = o.wake_margin;
  s.h = o.h;
  s.iterations = static_cast<int>(o.iterations);
  s.active_threshold = o.active_set;
  s.seed = o.seed;
  s.threads = static_cast<int>(o.threads);
  s.adaptive_threads = !o.fixed_threads;
  s.truck_config = o.truck_config;
  s.impact_holds_compliant = o.impact_joints == "held";
  s.impact_onset_only = o.impacts == "onset";
  char name[160];
  std::snprintf(name, sizeof name, "runs/%s_%s_H%g_%gkmh%s_%s", o.scenario.c_str(), o.berm.c_str(), o.height, o.speed,
                o.angle ? ("_b" + std::to_string(static_cast<int>(std::lround(*o.angle)))).c_str() : "",
                resolution.c_str());
  const std::string out = o.out.empty() ? std::string(name) : o.out;
  // Output paths are checked before anything runs (not after the run).
  if (!o.save_berm.empty()) cli::requireWritableFile("--save-berm", o.save_berm, runUsage());
  cli::requireWritableFolder("--out", out, runUsage());

  std::fprintf(stderr, "berm_sim: run %s, %s H = %g m, %g km/h, resolution %s, %d thread(s)\n", o.scenario.c_str(),
               type.c_str(), o.height, o.speed, resolution.c_str(), s.threads);
  FillProgressPrinter berm_printer("berm_sim: berm");
  s.berm_progress = std::ref(berm_printer);  // one printer (one clock) for every phase
  double next = 0.0;
  std::chrono::steady_clock::time_point released;
  s.progress = [&](double t, double v, double x) {
    if (t + 1e-9 < next) return;
    if (t == 0.0) released = std::chrono::steady_clock::now();
    next += 0.5;
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - released).count();
    char eta[64] = "";
    // An upper bound: the run ends at the time limit at the latest.
    if (t > 0.0) std::snprintf(eta, sizeof eta, ", ETA at most %.0f s", (s.max_time_s - t) * wall / t);
    std::fprintf(stderr, "berm_sim: t %5.2f / %g s simulated, speed %5.2f km/h, front-most wheel x %6.2f m, %.0f s wall%s\n",
                 t, s.max_time_s, 3.6 * v, x, wall, eta);
  };
  ScenarioResult r;
  if (o.render) {
    ScenarioRun run(s);
    FrameRecorder rec(out + "/frames", run, o.ro);
    rec.frame(run);
    while (run.step()) rec.frame(run);
    r = run.finish();
    std::fprintf(stderr, "berm_sim: rendered %s\n", rec.finish(run).c_str());
  } else {
    r = runScenario(s);
  }
  writeScenarioOutputs(out, r);
  if (o.profile) {
    const std::string table = profileTable(r);
    writeFileAtomically(out + "/profile.md", table);
    std::fprintf(stderr, "berm_sim: profile (wall time by stage of the step):\n%s", table.c_str());
  }
  const std::string json = scenarioJson(r);
  char summary[400];
  std::snprintf(summary, sizeof summary,
                "%s %s H %.2f m at %.1f km/h (beta %.0f deg, %s, %zu particles): %s, C1 %s, C2 %s, wheel %.2f m past "
                "contact, climb %.2f m, %.1f s simulated, %.0f s wall -> %s",
                scenarioName(r.scenario), r.berm.c_str(), r.height_m, r.speed_kmh, r.angle_deg, r.resolution.c_str(),
                r.particles, r.stopped ? "stopped" : r.end_reason.c_str(), r.criteria.passed_c1 ? "passed" : "held",
                r.lines.c2_applies ? (r.criteria.passed_c2 ? "passed" : "held") : "n/a", r.criteria.max_wheel_x_m,
                r.criteria.max_climb_m, r.stop_time_s, r.wall_s, out.c_str());
  if (o.json) {
    std::printf("%s\n", json.c_str());
    std::fprintf(stderr, "berm_sim: %s\n", summary);
  } else {
    std::printf("%s\n", summary);
  }
  if (r.end_reason == "berm_end")
    std::fprintf(stderr,
                 "berm_sim: warning: the truck reached an end of the %g m berm, where the end wall holds the rock: the "
                 "verdict is not about the berm; run again with a longer --length\n",
                 r.length_m);
  return 0;
}

}  // namespace berm_sim
