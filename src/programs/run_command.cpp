// `berm_sim run`: one truck-berm run (scenario.h). See docs/cli.md.
#include <sys/stat.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>

#include "berm_sim/assets/asset_error.h"
#include "berm_sim/assets/output_files.h"
#include "berm_sim/assets/berm_file.h"
#include "berm_sim/assets/yaml_util.h"
#include "berm_sim/render/run_frames.h"
#include "berm_sim/study/fill_progress.h"
#include "berm_sim/study/run_profile.h"
#include "berm_sim/study/scenario.h"
#include "cli.h"
#include "commands.h"

namespace berm_sim {

namespace {

const char* kRunUsage =
    "usage: berm_sim run [options]\n"
    "\n"
    "One run of the loaded CAT 797F against a berm (model.md sections 6 and 7).\n"
    "Writes <out>/result.json and <out>/timeseries.csv and prints a one-line\n"
    "summary (with --json: the result JSON as one line on stdout).\n"
    "\n"
    "Options (the same keys, without the dashes and with _ for -, in --file):\n"
    "  --file FILE        a YAML file of these options; the command line overrides it\n"
    "  --scenario S       exactly S1 (reversing), S2 (head-on), S3 (shallow angle), S4 (skid)\n"
    "                     (default S2)\n"
    "  --berm T           tri, tra1, tra2 (Table 8; default tri)\n"
    "  --height M         berm height H (default 2)\n"
    "  --top-width M      top width B (default: 0, 1, 2 m for tri, tra1, tra2)\n"
    "  --batter-deg D     mould batter angle (default 40)\n"
    "  --length M         berm length (default 30 for S1/S2, 60 for S3/S4)\n"
    "  --speed-kmh V      approach speed (default 20; at most 200)\n"
    "  --angle-deg B      approach angle beta between berm axis and travel\n"
    "                     (default 90 for S1/S2, 30 for S3, 0 for S4)\n"
    "  --skid-ratio S     S4: share of the speed toward the berm (default 0.5)\n"
    "  --load L           loaded or empty (default loaded)\n"
    "  --resolution R     coarse (PSD x 2, 1/8 of the particles, quick), medium (PSD x\n"
    "                     1.4, about 1/3) or full (the study's PSD); default coarse.\n"
    "                     Measured against full on the back analysis and on S1\n"
    "                     (docs/fidelity.md): see RESOLUTION below\n"
    "  --berm-file FILE   use a saved berm (a regular file) instead of generating one\n"
    "                     (its geometry and PSD scale, so its resolution, win)\n"
    "  --save-berm FILE   save the generated berm for reuse (with --berm-file)\n"
    "  --clearance M      gap between the truck and the near toe at the start (0.5)\n"
    "  --max-time S       simulated time limit after the release (default 20)\n"
    "  --sleep-speed V    let rock slower than V m/s for 50 ms, farther than the wake\n"
    "                     margin from the truck, sleep (frozen; docs/physics.md \"Sleeping\"); 0: off\n"
    "  --wake-margin M    rock within M m of the truck's bounds stays awake (default 3)\n"
    "  --seed N           berm sampling seed, an integer in [0, 9e15] (default 1)\n"
    "  --h S              time step (default: the resolution's, 1e-3 s)\n"
    "  --iterations N     most PGS sweeps per step (default: the resolution's, 100)\n"
    "  --threads N        solver threads, 1-256 (default 1)\n"
    "  --fixed-threads    every step on exactly N threads (default: a step may use\n"
    "                     fewer when that measures faster, e.g. on a busy machine;\n"
    "                     the results are the same for any thread count)\n"
    "  --truck-config FILE  truck extension file (default: the package's config/truck.yaml)\n"
    "  --impact-joints J  free (default): the compliant joints (tyre locks, struts) take\n"
    "                     no impulse in the impact stage; held: they are kept at\n"
    "                     velocity level there (docs/fidelity.md)\n"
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
    "RESOLUTION: the presets against full (docs/fidelity.md, 2026-12-22).\n"
    "Back analysis (30 m, seed 1), wheel displacement past first contact:\n"
    "  full    1.16 / 1.18 m (left / right; the study's model: 1.6 m)\n"
    "  medium  1.13 / 1.17 m (-2.5 / -1.0 %)\n"
    "  coarse  1.09 / 1.13 m (-6.0 / -4.2 %): within 10 %, so coarse is the default\n"
    "S1 Tri H 2 m, 14 m berm, 15 km/h (coarse, medium: seeds 1-3; full: seed 1):\n"
    "  full    stops 0.91 m short of the centreline, wheels 2.45 m past contact\n"
    "  medium  stops 1.30 m short, 1.90 m past contact (-22 %); C1 critical ~5 % high\n"
    "  coarse  stops 1.70 m short, 1.68 m past contact (-31 %); C1 critical ~18 % high\n"
    "Near a critical velocity on a steep, ploughed flank (S1), decide on medium or full.\n"
    "\n"
    "Exit status: 0 the run finished (stopped or not), 2 bad usage, 3 a rejected\n"
    "input file or a numerical blow-up. Nothing is written for bad input.\n";

[[noreturn]] void usageError(const std::string& msg) { cli::usageError(msg, kRunUsage); }

struct RunOptions {
  std::string scenario = scenarioName(Scenario::S2), berm = "tri", load = "loaded", resolution = "coarse";
  double height = 2.0, top_width = NAN, batter = 40.0, length = NAN, speed = 20.0, angle = NAN, skid = 0.5;
  double clearance = 0.5, max_time = 20.0;
  double sleep_speed = 0.0, wake_margin = 3.0;
  double h = NAN, iterations = NAN;  // NaN: the resolution preset's
  std::string berm_file, save_berm, out, truck_config, impact_joints = "free";
  std::uint64_t seed = 1;
  double threads = 1;
  bool fixed_threads = false;
  bool json = false, render = false, profile = false;
  RunRenderOptions ro;
};

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

/// Sets one option from its name (without dashes, '-' or '_') and text.
void setOption(RunOptions& o, const std::string& name, const std::string& v) {
  auto number = [&]() { return cli::parseNumber("--" + name, v, kRunUsage); };
  std::string n = name;
  std::replace(n.begin(), n.end(), '_', '-');
  if (n == "scenario") o.scenario = v;  // exactly a scenario's name (check)
  else if (n == "berm") o.berm = lower(v);
  else if (n == "height") o.height = number();
  else if (n == "top-width") o.top_width = number();
  else if (n == "batter-deg") o.batter = number();
  else if (n == "length") o.length = number();
  else if (n == "speed-kmh") o.speed = number();
  else if (n == "angle-deg") o.angle = number();
  else if (n == "skid-ratio") o.skid = number();
  else if (n == "load") o.load = v;
  else if (n == "resolution") o.resolution = v;
  else if (n == "berm-file") o.berm_file = v;
  else if (n == "save-berm") o.save_berm = v;
  else if (n == "clearance") o.clearance = number();
  else if (n == "max-time") o.max_time = number();
  else if (n == "sleep-speed") o.sleep_speed = number();
  else if (n == "wake-margin") o.wake_margin = number();
  else if (n == "seed") o.seed = cli::parseSeed("--seed", v, kRunUsage);
  else if (n == "h") o.h = number();
  else if (n == "iterations") o.iterations = number();
  else if (n == "threads") o.threads = number();
  else if (n == "fixed-threads") o.fixed_threads = cli::parseBool(name, v, kRunUsage);
  else if (n == "out") o.out = v;
  else if (n == "truck-config") o.truck_config = v;
  else if (n == "impact-joints") o.impact_joints = v;
  else if (n == "json") o.json = cli::parseBool(name, v, kRunUsage);
  else if (n == "render") o.render = cli::parseBool(name, v, kRunUsage);
  else if (n == "profile") o.profile = cli::parseBool(name, v, kRunUsage);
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

void check(const RunOptions& o) {
  if (!isScenarioName(o.scenario)) usageError("--scenario must be " + scenarioNames() + ", got '" + o.scenario + "'");
  if (o.berm != "tri" && o.berm != "tra1" && o.berm != "tra2") usageError("--berm must be tri, tra1 or tra2");
  if (!(o.height > 0.0 && o.height <= 10.0)) usageError("--height must be in (0, 10] m");
  if (!std::isnan(o.top_width) && !(o.top_width >= 0.0 && o.top_width <= 20.0)) usageError("--top-width must be in [0, 20] m");
  if (!(o.batter > 5.0 && o.batter < 85.0)) usageError("--batter-deg must be in (5, 85) deg");
  if (!std::isnan(o.length) && !(o.length >= 5.0 && o.length <= 200.0)) usageError("--length must be in [5, 200] m");
  if (!(o.speed > 0.0 && o.speed <= 200.0)) usageError("--speed-kmh must be in (0, 200] km/h");
  if (!std::isnan(o.angle) && !(o.angle >= 0.0 && o.angle <= 90.0)) usageError("--angle-deg must be in [0, 90] deg");
  if (!(o.skid > 0.0 && o.skid < 1.0)) usageError("--skid-ratio must be in (0, 1)");
  if (o.load != "loaded" && o.load != "empty") usageError("--load must be loaded or empty");
  try {
    resolutionPsdScale(o.resolution);
  } catch (const std::invalid_argument&) {
    usageError("--resolution must be " + resolutionNames() + ", got '" + o.resolution + "'");
  }
  if (!(o.clearance >= 0.0 && o.clearance <= 20.0)) usageError("--clearance must be in [0, 20] m");
  if (!(o.max_time > 0.0 && o.max_time <= 600.0)) usageError("--max-time must be in (0, 600] s");
  if (!(o.sleep_speed >= 0.0 && o.sleep_speed <= 1.0)) usageError("--sleep-speed must be in [0, 1] m/s");
  if (!(o.wake_margin >= 0.0 && o.wake_margin <= 100.0)) usageError("--wake-margin must be in [0, 100] m");
  if (!std::isnan(o.h) && !(o.h >= 1e-5 && o.h <= 1e-2)) usageError("--h must be in [1e-5, 1e-2] s");
  if (!std::isnan(o.iterations) && !(o.iterations >= 1 && o.iterations <= 10000 && o.iterations == std::floor(o.iterations)))
    usageError("--iterations must be an integer in 1-10000");
  if (o.threads < 1 || o.threads > 256 || o.threads != std::floor(o.threads)) usageError("--threads must be 1-256");
  if (o.impact_joints != "free" && o.impact_joints != "held")
    usageError("--impact-joints must be free or held, got '" + o.impact_joints + "'");
  if (!o.berm_file.empty() && !o.save_berm.empty()) usageError("--save-berm and --berm-file exclude each other");
  try {
    validate(o.ro);
  } catch (const std::invalid_argument& e) {
    usageError(e.what());
  }
  if (!o.berm_file.empty()) {
    // stat, not open: opening a FIFO would wait for a writer.
    struct stat st;
    if (::stat(o.berm_file.c_str(), &st) != 0)
      usageError("--berm-file: cannot open '" + o.berm_file + "': " + std::strerror(errno));
    if (!S_ISREG(st.st_mode)) usageError("--berm-file: '" + o.berm_file + "' is not a regular file");
  }
}

/// The options from --file and the command line, checked; false for --help.
bool readOptions(int argc, char** argv, RunOptions& o) {
  // A --file is read first, so that the command line overrides it.
  if (!cli::parseOptions(argc, argv, kRunUsage, {"json", "render", "profile", "fixed-threads"},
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

  ScenarioSpec s = studyScenarioSpec(parseScenario(o.scenario), o.berm, o.height, o.speed, o.resolution,
                                     std::isnan(o.length) ? 0.0 : o.length);
  const std::string type = s.berm.type;
  if (!std::isnan(o.top_width)) s.berm.top_width = o.top_width;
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
  if (!std::isnan(o.h)) s.h = o.h;
  if (!std::isnan(o.iterations)) s.iterations = static_cast<int>(o.iterations);
  s.seed = o.seed;
  s.threads = static_cast<int>(o.threads);
  s.adaptive_threads = !o.fixed_threads;
  s.truck_config = o.truck_config;
  s.impact_holds_compliant = o.impact_joints == "held";
  char name[160];
  std::snprintf(name, sizeof name, "runs/%s_%s_H%g_%gkmh%s_%s", o.scenario.c_str(), o.berm.c_str(), o.height, o.speed,
                std::isnan(o.angle) ? "" : ("_b" + std::to_string(static_cast<int>(std::lround(o.angle)))).c_str(),
                resolution.c_str());
  const std::string out = o.out.empty() ? std::string(name) : o.out;
  // Output paths are checked before anything runs (not after the run).
  if (!o.save_berm.empty()) cli::requireWritableFile("--save-berm", o.save_berm, kRunUsage);
  cli::requireWritableFolder("--out", out, kRunUsage);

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
