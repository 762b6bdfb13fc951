#include "berm_sim/study/sweep.h"

#include <algorithm>
#include <chrono>
#include <cerrno>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <filesystem>
#include <map>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "berm_sim/assets/asset_error.h"
#include "berm_sim/assets/json_line.h"
#include "berm_sim/assets/output_files.h"
#include "berm_sim/assets/yaml_util.h"
#include "berm_sim/study/fill_progress.h"

namespace berm_sim {

namespace {

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

std::string csvNum(double v) {
  if (!std::isfinite(v)) return "";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

bool knownBerm(const std::string& b) { return b == "tri" || b == "tra1" || b == "tra2"; }

std::string lowerBerm(std::string type) {
  for (char& ch : type) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return type;
}

double bermLength(const SweepSpec& spec, Scenario scenario) {
  if (spec.length_m > 0.0) return spec.length_m;
  return scenarioFacts(scenario).default_length_m;
}

/// The last line of a configuration: C2, or C1 where C2 does not apply (S1).
bool passedLastLine(const SweepRunSummary& r) {
  return r.max_wheel_pos_m >= (r.c2_applies ? r.c2_x_m : r.c1_x_m);
}

void validateSpec(const SweepSpec& s) {
  if (s.scenarios.empty()) throw std::invalid_argument("sweep: no scenarios");
  for (Scenario sc : s.scenarios)
    if (!scenarioFacts(sc).in_study)
      throw std::invalid_argument(std::string("sweep: scenario '") + scenarioName(sc) + "' is not one of the study's (" +
                                  scenarioNames(true) + ")");
  for (const std::string& b : s.berms)
    if (!knownBerm(b)) throw std::invalid_argument("sweep: unknown berm '" + b + "' (tri, tra1, tra2)");
  if (s.heights.empty()) throw std::invalid_argument("sweep: no heights");
  for (double h : s.heights)
    if (!inRange(RunParam::height, h))
      throw std::invalid_argument("sweep: heights must be in " + rangeText(RunParam::height) + ", got " + fmt(h));
  for (double v : s.speeds)
    if (!inRange(RunParam::speed_kmh, v))
      throw std::invalid_argument("sweep: speeds must be in " + rangeText(RunParam::speed_kmh) + ", got " + fmt(v));
  if (!(s.speed_step_kmh > 0.0 && s.speed_step_kmh <= 100.0))
    throw std::invalid_argument("sweep: the speed step must be in (0, 100] km/h");
  for (double a : s.s3_angles)
    if (!(a >= 1.0 && a < 90.0)) throw std::invalid_argument("sweep: S3 angles must be in [1, 90) deg, got " + fmt(a));
  try {
    resolutionPsdScale(s.resolution);
  } catch (const std::invalid_argument&) {
    throw std::invalid_argument("sweep: the resolution must be " + resolutionNames() + ", got '" + s.resolution + "'");
  }
  if (!(s.length_m <= 0.0 || inRange(RunParam::length, s.length_m)))
    throw std::invalid_argument("sweep: the berm length must be in " + rangeText(RunParam::length));
  if (!inRange(RunParam::max_time, s.max_time_s))
    throw std::invalid_argument("sweep: the time limit must be in " + rangeText(RunParam::max_time));
  if (s.jobs < 1 || s.jobs > 256) throw std::invalid_argument("sweep: jobs must be 1-256");
  if (!inRange(RunParam::threads, s.threads_per_run))
    throw std::invalid_argument("sweep: threads per run must be " + rangeText(RunParam::threads));
  if (s.seeds.empty()) throw std::invalid_argument("sweep: no seeds");
  if (s.seeds.size() > 1000) throw std::invalid_argument("sweep: at most 1000 seeds");
  for (std::size_t i = 0; i < s.seeds.size(); ++i)
    if (std::count(s.seeds.begin(), s.seeds.begin() + static_cast<long>(i), s.seeds[i]))
      throw std::invalid_argument("sweep: seed " + std::to_string(s.seeds[i]) + " is given twice");
  if (s.out_dir.empty()) throw std::invalid_argument("sweep: no output folder");
}

std::vector<std::uint64_t> sortedUnion(std::vector<std::uint64_t> a, const std::vector<std::uint64_t>& b) {
  a.insert(a.end(), b.begin(), b.end());
  std::sort(a.begin(), a.end());
  a.erase(std::unique(a.begin(), a.end()), a.end());
  return a;
}

/// sweep.json: the settings all runs in a sweep folder share, the seeds
/// swept into it and the seed its file names leave out.
std::string sweepJson(const SweepSpec& s) {
  // The numbers as %g prints them: claimFolder compares them as written.
  const Json j{{"resolution", s.resolution},
               {"seeds", s.seeds},
               {"unnamed_seed", s.unnamed_seed},
               {"max_time_s", jsonSig(s.max_time_s)},
               {"length_m", jsonSig(std::max(0.0, s.length_m))},
               {"active_set", jsonSig(s.active_threshold)},
               {"iterations", s.iterations}};
  return jsonLine(j) + "\n";
}

/// A seed in sweep.json.
std::uint64_t seedValue(const YamlNode& n) {
  try {
    return parseSweepSeed(n.asString());
  } catch (const std::invalid_argument& e) {
    throw AssetError(n.file(), n.path(), e.what());
  }
}

/// Writes sweep.json, or checks an existing one against this sweep and adds
/// the sweep's seeds to it. Returns the folder's unnamed seed.
std::uint64_t claimFolder(const SweepSpec& s) {
  makeDirectories(s.out_dir + "/runs");
  makeDirectories(s.out_dir + "/berms");
  const std::string file = s.out_dir + "/sweep.json";
  if (!fileExists(file)) {
    SweepSpec fresh = s;
    fresh.seeds = sortedUnion(s.seeds, {});
    fresh.unnamed_seed = 1;
    writeFileAtomically(file, sweepJson(fresh));
    return fresh.unnamed_seed;
  }
  SweepSpec theirs = readSweepFolder(s.out_dir);
  auto mismatch = [&](const std::string& what, const std::string& their, const std::string& ours) {
    throw AssetError(file, what,
                     "this folder holds a sweep with " + what + " " + their + ", this sweep asks for " + ours +
                         ": choose another --out, or the same settings to resume");
  };
  // Compared as written: sweep.json holds the values printed with %g.
  if (theirs.resolution != s.resolution) mismatch("resolution", theirs.resolution, s.resolution);
  if (fmt(theirs.max_time_s) != fmt(s.max_time_s)) mismatch("max_time_s", fmt(theirs.max_time_s), fmt(s.max_time_s));
  if (fmt(theirs.length_m) != fmt(std::max(0.0, s.length_m)))
    mismatch("length_m", fmt(theirs.length_m), fmt(std::max(0.0, s.length_m)));
  if (fmt(theirs.active_threshold) != fmt(s.active_threshold))
    mismatch("active_set", fmt(theirs.active_threshold), fmt(s.active_threshold));
  if (theirs.iterations != s.iterations)
    mismatch("iterations", std::to_string(theirs.iterations), std::to_string(s.iterations));
  // Other seeds extend the folder: each seed's berms and runs have their own
  // files, as other heights or speeds do.
  const std::vector<std::uint64_t> all = sortedUnion(theirs.seeds, s.seeds);
  if (all != theirs.seeds) {
    theirs.seeds = all;
    writeFileAtomically(file, sweepJson(theirs));
  }
  return theirs.unnamed_seed;
}

/// "" for the folder's unnamed seed, else "_s<seed>".
std::string seedTag(const SweepSpec& spec, std::uint64_t seed) {
  return seed == spec.unnamed_seed ? std::string() : "_s" + std::to_string(seed);
}

}  // namespace

std::string SweepConfig::key() const {
  std::string k = scenarioName(scenario);
  if (scenarioFacts(scenario).sweeps_angle) k += "_b" + fmt(angle_deg);
  return k + "_" + berm + "_H" + fmt(height_m);
}

SweepRunSummary runSummary(const ScenarioResult& r) {
  SweepRunSummary s;
  s.config.scenario = r.scenario;
  s.config.angle_deg = r.angle_deg;
  s.config.berm = lowerBerm(r.berm);
  s.config.height_m = r.height_m;
  s.speed_kmh = r.speed_kmh;
  s.top_width_m = r.top_width_m;
  s.resolution = r.resolution;
  s.particles = r.particles;
  s.stopped = r.stopped;
  s.end_reason = r.end_reason;
  s.passed_c1 = r.criteria.passed_c1;
  s.passed_c2 = r.lines.c2_applies && r.criteria.passed_c2;
  s.c2_applies = r.lines.c2_applies;
  s.c1_x_m = r.lines.c1_x;
  s.c2_x_m = r.lines.c2_x;
  s.max_wheel_pos_m = r.criteria.max_wheel_pos_m;
  s.max_wheel_x_m = r.criteria.max_wheel_x_m;
  s.max_climb_m = r.criteria.max_climb_m;
  s.wall_s = r.wall_s;
  return s;
}

SweepRunSummary readRunSummary(const std::string& file) {
  const YamlNode y = YamlNode::loadFile(file);
  if (!y.isMap()) throw AssetError(file, "", "not a run result (expected a JSON object)");
  SweepRunSummary s;
  s.run = std::filesystem::path(file).parent_path().filename().string();
  try {
    s.config.scenario = parseScenario(y.getString("scenario"));
  } catch (const std::invalid_argument& e) {
    throw AssetError(file, "scenario", e.what());
  }
  s.config.angle_deg = y.getDouble("angle_deg");
  s.config.berm = lowerBerm(y.getString("berm"));
  s.config.height_m = y.getDouble("height_m");
  s.speed_kmh = y.getDouble("speed_kmh");
  s.top_width_m = y.getDouble("top_width_m");
  s.resolution = y.getString("resolution");
  s.particles = static_cast<std::size_t>(y.getDouble("particles"));
  s.stopped = y.getBool("stopped");
  s.end_reason = y.has("end_reason") ? y.getString("end_reason") : std::string();
  s.passed_c1 = y.getBool("passed_c1");
  s.c2_applies = y.has("passed_c2");  // null in S1
  s.passed_c2 = s.c2_applies && y.getBool("passed_c2");
  s.c1_x_m = y.getDouble("c1_x_m");
  s.c2_x_m = y.has("c2_x_m") ? y.getDouble("c2_x_m") : NAN;
  s.max_wheel_pos_m = y.getDouble("max_wheel_pos_m");
  s.max_wheel_x_m = y.getDouble("max_wheel_x_m");
  s.max_climb_m = y.getDouble("max_climb_m");
  s.wall_s = y.getDouble("wall_s");
  return s;
}

std::vector<SweepConfig> sweepConfigs(const SweepSpec& spec) {
  validateSpec(spec);
  std::vector<SweepConfig> base;
  for (Scenario sc : spec.scenarios) {
    const ScenarioFacts& f = scenarioFacts(sc);
    const std::vector<double> angles = f.sweeps_angle ? spec.s3_angles : std::vector<double>{f.default_angle_deg};
    std::vector<std::string> berms = spec.berms;
    if (berms.empty())
      berms = f.sweep_all_berms ? std::vector<std::string>{"tri", "tra1", "tra2"} : std::vector<std::string>{"tri"};
    for (double a : angles)
      for (const std::string& b : berms)
        for (double h : spec.heights) {
          SweepConfig c;
          c.scenario = sc;
          c.angle_deg = a;
          c.berm = b;
          c.height_m = h;
          if (std::none_of(base.begin(), base.end(), [&](const SweepConfig& o) { return o.key() == c.key(); }))
            base.push_back(c);
        }
  }
  std::vector<SweepConfig> out;
  for (const SweepConfig& b : base)
    for (std::uint64_t seed : sortedUnion(spec.seeds, {})) {
      out.push_back(b);
      out.back().seed = seed;
    }
  return out;
}

std::vector<double> sweepSpeeds(const SweepSpec& spec, Scenario scenario) {
  std::vector<double> v = spec.speeds;
  if (v.empty()) {
    const double lo = scenarioFacts(scenario).sweep_speed_min_kmh, hi = scenarioFacts(scenario).sweep_speed_max_kmh;
    for (int i = 0; lo + i * spec.speed_step_kmh <= hi + 1e-9; ++i) v.push_back(lo + i * spec.speed_step_kmh);
  }
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  return v;
}

std::string sweepBermFile(const SweepSpec& spec, const SweepConfig& c) {
  return "berms/" + c.berm + "_H" + fmt(c.height_m) + "_L" + fmt(bermLength(spec, c.scenario)) +
         seedTag(spec, c.seed) + ".berm";
}

std::string sweepRunDir(const SweepSpec& spec, const SweepConfig& c, double speed_kmh) {
  return "runs/" + c.key() + seedTag(spec, c.seed) + "_" + fmt(speed_kmh) + "kmh";
}

std::uint64_t parseSweepSeed(const std::string& text) {
  const bool digits = !text.empty() && text.find_first_not_of("0123456789") == std::string::npos;
  errno = 0;
  const unsigned long long v = digits ? std::strtoull(text.c_str(), nullptr, 10) : 0;
  if (!digits || errno == ERANGE)
    throw std::invalid_argument("a seed must be a non-negative whole number below 2^64, got '" + text + "'");
  return static_cast<std::uint64_t>(v);
}

std::uint64_t sweepRunSeed(const SweepSpec& spec, const std::string& name) {
  // <key>[_s<n>]_<v>kmh; no part of a key starts with a lower-case s.
  const std::size_t speed = name.rfind('_');
  if (speed == std::string::npos || speed == 0) return spec.unnamed_seed;
  const std::size_t tag = name.rfind('_', speed - 1);
  if (tag == std::string::npos || name.compare(tag, 2, "_s") != 0) return spec.unnamed_seed;
  try {
    return parseSweepSeed(name.substr(tag + 2, speed - tag - 2));
  } catch (const std::invalid_argument&) {
    return spec.unnamed_seed;
  }
}

ScenarioSpec sweepRunSpec(const SweepSpec& spec, const SweepConfig& c, double speed_kmh) {
  // Height and length as sweep.json and the Slurm task lists write them
  // (%g): a berm made by a local sweep and one made by a Slurm task are then
  // the same berm, and each passes the other's checkSweepBerm.
  const auto asWritten = [](double v) { return std::strtod(fmt(v).c_str(), nullptr); };
  ScenarioSpec s = studyScenarioSpec(c.scenario, c.berm, asWritten(c.height_m), speed_kmh, spec.resolution,
                                     asWritten(bermLength(spec, c.scenario)));
  s.angle_deg = c.angle_deg;
  s.seed = c.seed;
  s.max_time_s = spec.max_time_s;
  s.active_threshold = spec.active_threshold;
  s.iterations = spec.iterations;
  s.threads = spec.threads_per_run;
  s.berm_file = spec.out_dir + "/" + sweepBermFile(spec, c);
  if (spec.adjust) spec.adjust(s);
  return s;
}

namespace {

using RunGroup = std::vector<const SweepRunSummary*>;

/// The rows of one configuration on one seed: C1, and C2 where it applies.
std::vector<CriticalRow> seedRows(const RunGroup& g, double vmax) {
  const SweepRunSummary& first = *g.front();
  std::size_t particles = 0;
  std::vector<SpeedRun> sr;
  for (const SweepRunSummary* r : g) {
    particles = std::max(particles, r->particles);
    sr.push_back({r->speed_kmh, r->max_wheel_pos_m});
  }
  std::vector<CriticalRow> rows;
  for (int crit = 1; crit <= 2; ++crit) {
    if (crit == 2 && !first.c2_applies) continue;
    CriticalRow row;
    row.config = first.config;
    row.top_width_m = first.top_width_m;
    row.criterion = crit == 1 ? "C1" : "C2";
    row.line_x_m = crit == 1 ? first.c1_x_m : first.c2_x_m;
    row.cv = criticalVelocity(sr, row.line_x_m);
    row.max_modelled_kmh = vmax;
    row.runs = g.size();
    row.resolution = first.resolution;
    row.particles = particles;
    rows.push_back(row);
  }
  return rows;
}

/// Sets the spread over the seeds in each of one configuration's rows.
void setSpreads(std::vector<CriticalRow>& rows) {
  for (const char* crit : {"C1", "C2"}) {
    std::vector<CriticalVelocity> cvs;
    for (const CriticalRow& r : rows)
      if (r.criterion == crit) cvs.push_back(r.cv);
    if (cvs.empty()) continue;
    const SeedSpread spread = seedSpread(cvs);
    for (CriticalRow& r : rows)
      if (r.criterion == crit) r.spread = spread;
  }
}

}  // namespace

std::vector<CriticalRow> criticalVelocities(const std::vector<SweepRunSummary>& runs,
                                            const std::function<double(Scenario)>& max_speed_kmh) {
  std::vector<std::string> order;
  std::map<std::string, std::map<std::uint64_t, RunGroup>> groups;  // key -> seed -> runs
  for (const SweepRunSummary& r : runs) {
    const std::string k = r.config.key();
    if (!groups.count(k)) order.push_back(k);
    groups[k][r.config.seed].push_back(&r);
  }
  std::vector<CriticalRow> rows;
  for (const std::string& k : order) {
    const std::map<std::uint64_t, RunGroup>& seeds = groups[k];
    double vmax = max_speed_kmh ? max_speed_kmh(seeds.begin()->second.front()->config.scenario) : 0.0;
    for (const auto& g : seeds)
      for (const SweepRunSummary* r : g.second) vmax = std::max(vmax, r->speed_kmh);
    std::vector<CriticalRow> config_rows;
    for (const auto& g : seeds) {
      const std::vector<CriticalRow> more = seedRows(g.second, vmax);
      config_rows.insert(config_rows.end(), more.begin(), more.end());
    }
    setSpreads(config_rows);
    rows.insert(rows.end(), config_rows.begin(), config_rows.end());
  }
  return rows;
}

std::string resultsCsv(const std::vector<SweepRunSummary>& runs) {
  std::ostringstream o;
  o << "run,scenario,angle_deg,berm,height_m,top_width_m,speed_kmh,resolution,particles,stopped,passed_c1,passed_c2,"
       "stop_position_m,c1_x_m,c2_x_m,max_wheel_x_m,max_climb_m,wall_s,seed,end_reason\n";
  for (const SweepRunSummary& r : runs) {
    const std::string run = r.run.empty() ? sweepRunDir(SweepSpec(), r.config, r.speed_kmh).substr(5) : r.run;
    o << run << "," << scenarioName(r.config.scenario) << "," << csvNum(r.config.angle_deg)
      << "," << r.config.berm << "," << csvNum(r.config.height_m) << "," << csvNum(r.top_width_m) << ","
      << csvNum(r.speed_kmh) << "," << r.resolution << "," << r.particles << "," << (r.stopped ? 1 : 0) << ","
      << (r.passed_c1 ? 1 : 0) << "," << (r.c2_applies ? (r.passed_c2 ? "1" : "0") : "") << ","
      << csvNum(r.max_wheel_pos_m) << "," << csvNum(r.c1_x_m) << "," << (r.c2_applies ? csvNum(r.c2_x_m) : "") << ","
      << csvNum(r.max_wheel_x_m) << "," << csvNum(r.max_climb_m) << "," << csvNum(r.wall_s) << "," << r.config.seed
      << "," << r.end_reason << "\n";
  }
  return o.str();
}

std::string criticalVelocitiesCsv(const std::vector<CriticalRow>& rows) {
  std::ostringstream o;
  o << "scenario,angle_deg,berm,height_m,top_width_m,criterion,line_x_m,critical_kmh,kind,lo_kmh,hi_kmh,"
       "max_modelled_kmh,runs,resolution,particles,seed,seeds,seeds_interpolated,mean_kmh,min_kmh,max_kmh,mean_kind\n";
  for (const CriticalRow& r : rows) {
    const SeedSpread& sp = r.spread;
    o << scenarioName(r.config.scenario) << "," << csvNum(r.config.angle_deg) << "," << r.config.berm << ","
      << csvNum(r.config.height_m) << "," << csvNum(r.top_width_m) << "," << r.criterion << "," << csvNum(r.line_x_m)
      << "," << csvNum(r.cv.kmh) << "," << r.cv.kindName() << "," << csvNum(r.cv.lo_kmh) << "," << csvNum(r.cv.hi_kmh)
      << "," << csvNum(r.max_modelled_kmh) << "," << r.runs << "," << r.resolution << "," << r.particles << ","
      << r.config.seed << "," << sp.seeds << "," << sp.interpolated << "," << csvNum(sp.mean_kmh) << ","
      << csvNum(sp.min_kmh) << "," << csvNum(sp.max_kmh) << "," << sp.meanKind() << "\n";
  }
  return o.str();
}

namespace {
/// The spec makeSweepBerm generates configuration c's berm from.
ScenarioSpec sweepBermSpec(const SweepSpec& spec, const SweepConfig& c) {
  ScenarioSpec s = sweepRunSpec(spec, c, 10.0);
  s.berm_file.clear();
  return s;
}
}  // namespace

std::size_t makeSweepBerm(const SweepSpec& spec, const SweepConfig& c, const SweepBackend& backend,
                          const std::function<void(const FillProgress&)>& progress) {
  ScenarioSpec s = sweepBermSpec(spec, c);
  s.berm_progress = progress;
  makeDirectories(spec.out_dir + "/berms");
  return backend.make_berm(s, spec.out_dir + "/" + sweepBermFile(spec, c));
}

double sweepEtaSeconds(double mean_run_s, std::size_t pending, const std::vector<double>& running_elapsed_s,
                       std::size_t jobs, bool* lower_bound) {
  double left = mean_run_s * static_cast<double>(pending);
  bool past = false;
  for (double e : running_elapsed_s) {
    if (e >= mean_run_s) past = true;
    left += std::max(mean_run_s - e, 0.0);
  }
  if (lower_bound) *lower_bound = past;
  return left / static_cast<double>(std::max<std::size_t>(jobs, 1));
}

void checkSweepBerm(const SweepSpec& spec, const SweepConfig& c, const SweepBackend& backend) {
  backend.check_berm(sweepBermSpec(spec, c), spec.out_dir + "/" + sweepBermFile(spec, c));
}

SweepRunOutcome executeSweepRun(const SweepSpec& spec, const SweepConfig& c, double speed_kmh,
                                const SweepBackend& backend, const std::function<void(double)>& on_time) {
  ScenarioSpec s = sweepRunSpec(spec, c, speed_kmh);
  if (on_time) s.progress = [&on_time](double t, double, double) { on_time(t); };
  const std::string dir = spec.out_dir + "/" + sweepRunDir(spec, c, speed_kmh);
  const auto w0 = std::chrono::steady_clock::now();
  SweepRunOutcome o;
  try {
    if (!fileExists(s.berm_file))
      throw AssetError(s.berm_file, "", "the berm file does not exist (its berm was not generated, or its generation failed)");
    checkSweepBerm(spec, c, backend);
    const ScenarioResult res = backend.run(s);
    writeScenarioOutputs(dir, res);
    // The summary as result.json holds it (to its printed digits), as a
    // resumed or collected (Slurm) sweep reads it: the critical velocities
    // do not depend on how the results were gathered.
    o.summary = readRunSummary(dir + "/result.json");
    o.summary.config.seed = c.seed;
    o.ok = true;
  } catch (const std::exception& e) {
    o.error = e.what();
    try {
      makeDirectories(dir);
      writeFileAtomically(dir + "/error.txt", o.error + "\n");
    } catch (const std::exception&) {
      // The failure is still reported by the caller.
    }
  }
  o.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
  return o;
}

SweepSpec claimSweepFolder(const SweepSpec& spec) {
  validateSpec(spec);
  SweepSpec claimed = spec;
  claimed.unnamed_seed = claimFolder(spec);
  return claimed;
}

SweepSpec readSweepFolder(const std::string& out_dir) {
  const std::string file = out_dir + "/sweep.json";
  if (!fileExists(file)) throw AssetError(file, "", "not a sweep folder (no sweep.json): check --out");
  const YamlNode y = YamlNode::loadFile(file);
  SweepSpec s;
  s.out_dir = out_dir;
  s.resolution = y.getString("resolution");
  if (y.has("seeds")) {
    s.seeds.clear();
    for (const YamlNode& n : y.child("seeds").items()) s.seeds.push_back(seedValue(n));
    s.unnamed_seed = seedValue(y.child("unnamed_seed"));
  } else {
    // A folder made before seeds existed: one seed, its files unnamed.
    s.unnamed_seed = seedValue(y.child("seed"));
    s.seeds = {s.unnamed_seed};
  }
  s.max_time_s = y.getDouble("max_time_s");
  s.length_m = y.getDouble("length_m");
  // A folder made before the active-set sweeps ran every contact every sweep.
  s.active_threshold = y.has("active_set") ? y.getDouble("active_set") : 0.0;
  // A folder made before 2026-12-25 ran up to 100 sweeps a step.
  s.iterations = y.has("iterations") ? static_cast<int>(y.getDouble("iterations")) : 100;
  return s;
}

namespace {

/// The scheduler of runSweep: all state behind one mutex.
class SweepRunner {
 public:
  SweepRunner(const SweepSpec& spec, const SweepBackend& backend) : spec_(spec), backend_(backend) {
    configs_ = sweepConfigs(spec);
    std::vector<std::string> retried;  // error.txt of failed runs to run again
    for (std::size_t c = 0; c < configs_.size(); ++c) {
      const std::string bf = sweepBermFile(spec, configs_[c]);
      if (!berm_index_.count(bf)) {
        berm_index_[bf] = berms_.size();
        Berm b;
        b.file = bf;
        b.example = c;
        b.state = fileExists(spec.out_dir + "/" + bf) ? Berm::Ready : Berm::Missing;
        berms_.push_back(b);
      }
      config_berm_.push_back(berm_index_[bf]);
      std::vector<Run> rs;
      for (double v : sweepSpeeds(spec, configs_[c].scenario)) {
        Run r;
        r.config = c;
        r.speed = v;
        r.dir = sweepRunDir(spec, configs_[c], v);
        const std::string base = spec.out_dir + "/" + r.dir;
        if (fileExists(base + "/result.json")) {
          r.summary = readRunSummary(base + "/result.json");
          r.summary.config.seed = configs_[c].seed;
          r.state = Run::Done;
          ++status_.resumed;
          ++status_.done;
        } else if (fileExists(base + "/error.txt")) {
          if (spec.retry_failed) {
            retried.push_back(base + "/error.txt");  // removed once the berms are checked
          } else {
            r.state = Run::Failed;
            r.error = readTextFile(base + "/error.txt");
            ++status_.failed;
            failures_.push_back(r.dir.substr(5) + ": " + r.error + " (earlier sweep; --retry-failed runs it again)");
          }
        }
        rs.push_back(r);
        max_levels_ = std::max(max_levels_, rs.size());
      }
      runs_.push_back(rs);
      status_.total += rs.size();
    }
    applyCuts();
    // A berm already in the folder that a run still needs must be the one
    // this build would make (checkSweepBerm); checked before anything in the
    // folder changes. Finished configurations do not need theirs.
    std::vector<bool> checked(berms_.size(), false);
    for (std::size_t c = 0; c < configs_.size(); ++c) {
      const std::size_t b = config_berm_[c];
      if (berms_[b].state != Berm::Ready || checked[b]) continue;
      for (const Run& r : runs_[c]) {
        if (r.state != Run::Pending) continue;
        checkSweepBerm(spec, configs_[berms_[b].example], backend);
        checked[b] = true;
        break;
      }
    }
    for (const std::string& f : retried) std::remove(f.c_str());
  }

  SweepOutcome run(const std::function<void(const SweepStatus&)>& progress, double interval_s) {
    t0_ = std::chrono::steady_clock::now();
    std::vector<std::thread> workers;
    for (int j = 0; j < spec_.jobs; ++j) workers.emplace_back([this] { work(); });
    {
      std::unique_lock<std::mutex> lk(m_);
      auto next = std::chrono::steady_clock::now() + std::chrono::duration<double>(interval_s);
      while (true) {
        report_cv_.wait_until(lk, next, [&] { return !events_.empty() || finished_workers_ == spec_.jobs; });
        while (!events_.empty()) {
          const std::string e = events_.front();
          events_.pop_front();
          if (progress) {
            SweepStatus st = statusLocked();
            st.event = e;
            lk.unlock();
            progress(st);
            lk.lock();
          }
        }
        if (finished_workers_ == spec_.jobs) break;
        if (std::chrono::steady_clock::now() >= next) {
          next = std::chrono::steady_clock::now() + std::chrono::duration<double>(interval_s);
          if (progress) {
            const SweepStatus st = statusLocked();
            lk.unlock();
            progress(st);
            lk.lock();
          }
        }
      }
    }
    for (std::thread& t : workers) t.join();
    SweepOutcome out;
    std::lock_guard<std::mutex> lk(m_);
    out.runs = finishedLocked();
    out.critical = criticalLocked(out.runs);
    out.status = statusLocked();
    out.failures = failures_;
    return out;
  }

  void writeTables() {
    std::lock_guard<std::mutex> lk(m_);
    writeTablesLocked();
  }

 private:
  struct Berm {
    enum State { Missing, Generating, Ready, Failed } state = Missing;
    std::string file, error;
    std::size_t example = 0;  // a configuration on this berm
    std::string phase;        // while Generating: fillProgressPhase()
  };
  struct Run {
    enum State { Pending, Running, Done, Skipped, Failed } state = Pending;
    std::size_t config = 0;
    double speed = 0.0;
    std::string dir, error;
    SweepRunSummary summary;
    double sim_t = 0.0;
    std::chrono::steady_clock::time_point started;
  };
  struct Task {
    Run* run = nullptr;
    Berm* berm = nullptr;
  };

  void applyCuts() {
    if (spec_.all_speeds) return;
    for (std::vector<Run>& rs : runs_) {
      double cut = INFINITY;
      for (const Run& r : rs)
        if (r.state == Run::Done && passedLastLine(r.summary)) cut = std::min(cut, r.speed);
      for (Run& r : rs)
        if (r.state == Run::Pending && r.speed > cut) {
          r.state = Run::Skipped;
          ++status_.skipped;
        }
    }
  }

  /// The next task, or none (both null) when nothing can start now.
  Task pick() {
    for (std::size_t level = 0; level < max_levels_; ++level)
      for (std::size_t c = 0; c < runs_.size(); ++c) {
        if (level >= runs_[c].size()) continue;
        Run& r = runs_[c][level];
        if (r.state == Run::Pending && berms_[config_berm_[c]].state == Berm::Ready) return {&r, nullptr};
      }
    for (std::size_t c = 0; c < runs_.size(); ++c) {
      Berm& b = berms_[config_berm_[c]];
      if (b.state != Berm::Missing) continue;
      if (std::any_of(runs_[c].begin(), runs_[c].end(), [](const Run& r) { return r.state == Run::Pending; }))
        return {nullptr, &b};
    }
    return {};
  }

  bool anythingRunning() const {
    for (const Berm& b : berms_)
      if (b.state == Berm::Generating) return true;
    for (const std::vector<Run>& rs : runs_)
      for (const Run& r : rs)
        if (r.state == Run::Running) return true;
    return false;
  }

  void work() {
    std::unique_lock<std::mutex> lk(m_);
    while (true) {
      const Task t = pick();
      if (t.run) {
        t.run->state = Run::Running;
        t.run->started = std::chrono::steady_clock::now();
        lk.unlock();
        doRun(*t.run);
        lk.lock();
      } else if (t.berm) {
        t.berm->state = Berm::Generating;
        lk.unlock();
        doBerm(*t.berm);
        lk.lock();
      } else if (anythingRunning()) {
        work_cv_.wait(lk);
        continue;
      } else {
        break;
      }
      work_cv_.notify_all();
    }
    ++finished_workers_;
    report_cv_.notify_all();
    work_cv_.notify_all();
  }

  void doBerm(Berm& b) {
    std::string error;
    std::size_t n = 0;
    try {
      n = makeSweepBerm(spec_, configs_[b.example], backend_, [this, &b](const FillProgress& p) {
        std::string phase = fillProgressPhase(p);
        std::lock_guard<std::mutex> lk(m_);
        b.phase = std::move(phase);
      });
    } catch (const std::exception& e) {
      error = e.what();
    }
    std::lock_guard<std::mutex> lk(m_);
    if (error.empty()) {
      b.state = Berm::Ready;
      ++status_.berms_made;
      events_.push_back("berm " + b.file + ": " + std::to_string(n) + " particles");
    } else {
      b.state = Berm::Failed;
      b.error = error;
      // Every configuration on this berm fails: nothing can run on it.
      for (std::size_t c = 0; c < runs_.size(); ++c) {
        if (&berms_[config_berm_[c]] != &b) continue;
        for (Run& r : runs_[c]) {
          if (r.state != Run::Pending) continue;
          r.state = Run::Failed;
          ++status_.failed;
          failures_.push_back(r.dir.substr(5) + ": berm " + b.file + ": " + error);
        }
      }
      events_.push_back("berm " + b.file + " failed: " + error);
    }
    report_cv_.notify_all();
  }

  void doRun(Run& r) {
    const SweepRunOutcome o = executeSweepRun(spec_, configs_[r.config], r.speed, backend_, [this, &r](double t) {
      std::lock_guard<std::mutex> lk(m_);
      r.sim_t = t;
    });
    const SweepRunSummary& summary = o.summary;
    const double wall = o.wall_s;
    std::lock_guard<std::mutex> lk(m_);
    const std::string name = r.dir.substr(5);
    if (o.ok) {
      r.state = Run::Done;
      r.summary = summary;
      ++status_.done;
      run_wall_sum_ += wall;
      ++runs_timed_;
      applyCuts();
      char buf[200];
      std::snprintf(buf, sizeof buf, "%s: %s, stop position %.2f m, %.0f s", name.c_str(),
                    passedLastLine(summary) ? "passed" : summary.passed_c1 ? "passed C1" : "held",
                    summary.max_wheel_pos_m, wall);
      events_.push_back(buf);
    } else {
      r.state = Run::Failed;
      r.error = o.error;
      ++status_.failed;
      failures_.push_back(name + ": " + o.error);
      events_.push_back(name + " failed: " + o.error);
    }
    try {
      writeTablesLocked();
    } catch (const std::exception& e) {
      events_.push_back(std::string("cannot write the tables: ") + e.what());
    }
    report_cv_.notify_all();
  }

  std::vector<SweepRunSummary> finishedLocked() const {
    std::vector<SweepRunSummary> out;
    for (const std::vector<Run>& rs : runs_)
      for (const Run& r : rs)
        if (r.state == Run::Done) out.push_back(r.summary);
    return out;
  }

  std::vector<CriticalRow> criticalLocked(const std::vector<SweepRunSummary>& done) const {
    return criticalVelocities(done, [this](Scenario sc) { return sweepSpeeds(spec_, sc).back(); });
  }

  void writeTablesLocked() {
    const std::vector<SweepRunSummary> done = finishedLocked();
    writeFileAtomically(spec_.out_dir + "/results.csv", resultsCsv(done));
    writeFileAtomically(spec_.out_dir + "/critical_velocities.csv", criticalVelocitiesCsv(criticalLocked(done)));
  }

  SweepStatus statusLocked() const {
    SweepStatus st = status_;
    const auto now = std::chrono::steady_clock::now();
    st.elapsed_s = std::chrono::duration<double>(now - t0_).count();
    st.running.clear();
    std::size_t pending = 0;
    std::vector<double> running_elapsed;
    for (const Berm& b : berms_)
      if (b.state == Berm::Generating)
        st.running.push_back(b.file + ": generating" + (b.phase.empty() ? "" : ", " + b.phase));
    for (const std::vector<Run>& rs : runs_)
      for (const Run& r : rs) {
        if (r.state == Run::Pending) ++pending;
        if (r.state != Run::Running) continue;
        running_elapsed.push_back(std::chrono::duration<double>(now - r.started).count());
        char buf[160];
        std::snprintf(buf, sizeof buf, "%s t %.1f s", r.dir.substr(5).c_str(), r.sim_t);
        st.running.push_back(buf);
      }
    if (runs_timed_ > 0) {
      st.eta_s = sweepEtaSeconds(run_wall_sum_ / static_cast<double>(runs_timed_), pending, running_elapsed,
                                 spec_.jobs, &st.eta_lower_bound);
    } else if (pending + running_elapsed.size() == 0) {
      st.eta_s = 0.0;
    }
    return st;
  }

  const SweepSpec& spec_;
  const SweepBackend& backend_;
  std::vector<SweepConfig> configs_;
  std::vector<Berm> berms_;
  std::map<std::string, std::size_t> berm_index_;
  std::vector<std::size_t> config_berm_;
  std::vector<std::vector<Run>> runs_;  // per configuration, by speed
  std::size_t max_levels_ = 0;
  SweepStatus status_;
  std::vector<std::string> failures_;
  double run_wall_sum_ = 0.0;
  std::size_t runs_timed_ = 0;
  std::chrono::steady_clock::time_point t0_;
  std::mutex m_;
  std::condition_variable work_cv_, report_cv_;
  std::deque<std::string> events_;
  int finished_workers_ = 0;
};

}  // namespace

SweepOutcome runSweep(const SweepSpec& spec, const SweepBackend& backend,
                      const std::function<void(const SweepStatus&)>& progress, double progress_interval_s) {
  const SweepSpec claimed = claimSweepFolder(spec);
  SweepRunner runner(claimed, backend);
  runner.writeTables();
  return runner.run(progress, progress_interval_s);
}

}  // namespace berm_sim
