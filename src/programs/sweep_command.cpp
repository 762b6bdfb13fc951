// `berm_sim sweep`: speed sweeps, critical velocities and design charts
// (sweep.h). See docs/cli.md, "berm_sim sweep".
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <thread>
#include <unistd.h>
#include <vector>

#include "berm_sim/assets/asset_error.h"
#include "berm_sim/assets/output_files.h"
#include "berm_sim/study/package_files.h"
#include "berm_sim/study/run_parameters.h"
#include "berm_sim/study/sweep.h"
#include "berm_sim/study/sweep_slurm.h"
#include "cli.h"
#include "commands.h"

namespace berm_sim {

namespace {

const char* kSweepUsageIntro =
    "usage: berm_sim sweep [options]\n"
    "\n"
    "Runs every configuration (scenario x angle x berm x height) at increasing\n"
    "approach speeds, in parallel, and writes the critical velocities and design\n"
    "charts (model.md section 7). A killed sweep resumes where it stopped: run the\n"
    "same command again.\n"
    "\n"
    "Options (the same keys, without the dashes and with _ for -, in --file;\n"
    "lists are comma-separated or YAML lists):\n"
    "  --file FILE        a YAML file of these options; the command line overrides it\n"
    "  --scenarios LIST   of S1, S2, S3, S4 (default all four)\n"
    "  --berms LIST       of tri, tra1, tra2 (default Table 9: S1 tri, S2-S4 all three)\n"
    "  --heights LIST     berm heights in m (default 2,3,4)\n"
    "  --speeds LIST      approach speeds in km/h, or FROM:TO:STEP (default Table 9:\n"
    "                     S1 5-30, S2-S4 10-70, in --speed-step steps)\n"
    "  --speed-step V     default range step (default 5 km/h)\n"
    "  --angles LIST      S3 approach angles beta in deg (default 10,30)\n";
// Then the run parameters' --resolution and --length (run_parameters.h).
const char* kSweepUsageSeeds =
    "  --seeds LIST       berm realisations: sampling seeds, each configuration runs\n"
    "                     on the berm of each (default 1), integers in [0, 9e15];\n"
    "                     --seed N is --seeds N\n";
// Then the run parameters' --seed and --max-time.
const char* kSweepUsageJobs =
    "  --jobs N           runs at once (default: cores / threads)\n";
// Then the run parameters' --threads.
const char* kSweepUsageRest =
    "  --all-speeds       also run the speeds above a configuration's passing speed\n"
    "  --retry-failed     run again the runs an earlier sweep recorded as failed\n"
    "  --out DIR          sweep folder (default sweeps/<resolution>)\n"
    "  --no-charts        do not draw the design charts (scripts/design_charts)\n"
    "  --dry-run          list the configurations and runs, run nothing; with\n"
    "                     --backend slurm also write the batch scripts, submit nothing\n"
    "  --progress-interval S  seconds between progress lines (default 30)\n"
    "  -h, --help         this text\n"
    "\n"
    "On a Slurm cluster (docs/cluster.md):\n"
    "  --backend B        local (default: threads on this machine) or slurm: write\n"
    "                     job-array batch scripts (a berm array, then a run array\n"
    "                     after it) and submit them with sbatch; only runs without\n"
    "                     a result (and not queued) are submitted; all speeds run\n"
    "  --cpus-per-task N  per array task (default: --threads)\n"
    "  --mem M            per array task, as sbatch --mem (default 4G)\n"
    "  --time T           per array task, as sbatch --time (default 04:00:00)\n"
    "  --partition P      (default: the cluster's default partition)\n"
    "  --account A        (default: none)\n"
    "  --max-running N    array tasks running at once, at most (default: no limit)\n"
    "  --sbatch-arg ARG   one more sbatch option, e.g. --sbatch-arg --qos=long\n"
    "                     (repeatable)\n"
    "  --wait             after submitting, wait until the tasks have ended, then\n"
    "                     collect (polls every --progress-interval seconds)\n"
    "  --collect          gather the results in --out (every submission, and local\n"
    "                     runs) into the tables and charts, and report the tasks\n"
    "                     still queued and those that failed, with their logs\n"
    "\n"
    "Writes into DIR: sweep.json, berms/, runs/<config>[_s<seed>]_<v>kmh/{result.json,\n"
    "timeseries.csv} (no _s<seed> for seed 1), results.csv, critical_velocities.csv and\n"
    "charts/design_*.{png,svg};\n"
    "with slurm also slurm/submissions/<n>/ (task lists, batch scripts, jobs.txt, logs/).\n"
    "Exit status: 0 all runs finished (or submitted), 1 some runs failed (listed at\n"
    "the end), 2 bad usage, 3 a rejected file, 4 (--collect) some runs are still\n"
    "queued or running, 5 sbatch or squeue failed.\n";

/// The usage text: the lines of the options sweep shares with run (the rows
/// of the run parameters' table with kUseSweep) come from the table.
const char* sweepUsage() {
  static const std::string text =
      std::string(kSweepUsageIntro) + runOptionHelp(kUseSweep, RunParam::resolution) + runOptionHelp(kUseSweep, RunParam::length) +
      kSweepUsageSeeds + runOptionHelp(kUseSweep, RunParam::seed) + runOptionHelp(kUseSweep, RunParam::max_time) + kSweepUsageJobs +
      runOptionHelp(kUseSweep, RunParam::threads) + kSweepUsageRest;
  return text.c_str();
}

[[noreturn]] void usageError(const std::string& msg) { cli::usageError(msg, sweepUsage()); }

struct SweepOptions {
  SweepSpec spec;
  SlurmOptions slurm;
  std::string backend = "local";
  bool collect = false, wait = false;
  bool no_charts = false, dry_run = false, jobs_set = false;
  double progress_interval = 30.0;
};

std::vector<std::string> splitList(std::string text) {
  for (char& c : text)
    if (c == '[' || c == ']') c = ' ';
  std::vector<std::string> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto b = item.find_first_not_of(" \t"), e = item.find_last_not_of(" \t");
    if (b == std::string::npos) usageError("empty item in list '" + text + "'");
    out.push_back(item.substr(b, e - b + 1));
  }
  if (out.empty()) usageError("empty list");
  return out;
}

std::vector<double> numberList(const std::string& opt, const std::string& text) {
  std::vector<double> out;
  for (const std::string& s : splitList(text)) out.push_back(cli::parseNumber(opt, s, sweepUsage()));
  return out;
}

std::vector<double> speedList(const std::string& text) {
  if (text.find(':') == std::string::npos) return numberList("--speeds", text);
  std::vector<double> p;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ':')) p.push_back(cli::parseNumber("--speeds", item, sweepUsage()));
  if (p.size() != 3 || !(p[2] > 0.0) || !(p[1] >= p[0]))
    usageError("--speeds: FROM:TO:STEP needs FROM <= TO and STEP > 0, got '" + text + "'");
  if ((p[1] - p[0]) / p[2] > 1000) usageError("--speeds: more than 1000 speeds");
  std::vector<double> out;
  for (int i = 0; p[0] + i * p[2] <= p[1] + 1e-9; ++i) out.push_back(p[0] + i * p[2]);
  return out;
}

std::vector<std::uint64_t> seedList(const std::string& opt, const std::string& text) {
  std::vector<std::uint64_t> out;
  for (const std::string& item : splitList(text)) {
    out.push_back(cli::parseSeed(opt, item, sweepUsage()));
  }
  if (opt == "--seed" && out.size() != 1) usageError("--seed takes one seed; several: --seeds LIST");
  return out;
}

double wholeNumber(const std::string& opt, const std::string& v, double lo, double hi) {
  const double x = cli::parseNumber(opt, v, sweepUsage());
  if (x < lo || x > hi || x != std::floor(x))
    usageError(opt + " must be a whole number in [" + std::to_string(static_cast<long>(lo)) + ", " +
               std::to_string(static_cast<long>(hi)) + "]");
  return x;
}

/// An option that `berm_sim run` shares, checked by its row of the run
/// parameters' table (run_parameters.h) as run checks it.
double shared(RunParam p, double v) {
  try {
    checkRunParam(p, v, Spelling::Cli);
  } catch (const std::invalid_argument& e) {
    usageError(e.what());
  }
  return v;
}

std::string shared(RunParam p, const std::string& v) {
  try {
    checkRunChoice(p, v, Spelling::Cli);
  } catch (const std::invalid_argument& e) {
    usageError(e.what());
  }
  return v;
}

void setOption(SweepOptions& o, const std::string& name, const std::string& v) {
  std::string n = name;
  std::replace(n.begin(), n.end(), '_', '-');
  SweepSpec& s = o.spec;
  const std::string opt = "--" + n;
  auto flag = [&]() { return cli::parseBool(name, v, sweepUsage()); };
  if (n == "scenarios") {
    s.scenarios.clear();
    for (std::string x : splitList(v)) {
      if (x.size() == 1) x = "S" + x;
      if (x[0] == 's') x[0] = 'S';
      try {
        s.scenarios.push_back(parseScenario(x, true));
      } catch (const std::invalid_argument& e) {
        usageError(e.what());
      }
    }
  } else if (n == "berms") {
    s.berms.clear();
    for (std::string x : splitList(v)) {
      for (char& c : x) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      s.berms.push_back(x);
    }
  } else if (n == "heights") s.heights = numberList(opt, v);
  else if (n == "speeds") s.speeds = speedList(v);
  else if (n == "speed-step") s.speed_step_kmh = cli::parseNumber(opt, v, sweepUsage());
  else if (n == "angles") s.s3_angles = numberList(opt, v);
  else if (n == "resolution") s.resolution = shared(RunParam::resolution, v);
  else if (n == "length") s.length_m = shared(RunParam::length, cli::parseNumber(opt, v, sweepUsage()));
  else if (n == "seed" || n == "seeds") s.seeds = seedList(opt, v);
  else if (n == "max-time") s.max_time_s = shared(RunParam::max_time, cli::parseNumber(opt, v, sweepUsage()));
  else if (n == "jobs") {
    s.jobs = static_cast<int>(wholeNumber(opt, v, 1, 256));
    o.jobs_set = true;
  } else if (n == "threads") {
    s.threads_per_run = static_cast<int>(shared(RunParam::threads, cli::parseNumber(opt, v, sweepUsage())));
  } else if (n == "all-speeds") s.all_speeds = flag();
  else if (n == "retry-failed") s.retry_failed = flag();
  else if (n == "out") s.out_dir = v;
  else if (n == "no-charts") o.no_charts = flag();
  else if (n == "dry-run") o.dry_run = flag();
  else if (n == "progress-interval") {
    o.progress_interval = cli::parseNumber(opt, v, sweepUsage());
    if (!(o.progress_interval >= 1.0)) usageError("--progress-interval must be at least 1 s");
  } else if (n == "backend") {
    if (v != "local" && v != "slurm") usageError("--backend must be local or slurm, got '" + v + "'");
    o.backend = v;
  } else if (n == "collect") o.collect = flag();
  else if (n == "wait") o.wait = flag();
  else if (n == "cpus-per-task") o.slurm.cpus_per_task = static_cast<int>(wholeNumber(opt, v, 1, 1024));
  else if (n == "mem") o.slurm.mem = v;
  else if (n == "time") o.slurm.time = v;
  else if (n == "partition") o.slurm.partition = v;
  else if (n == "account") o.slurm.account = v;
  else if (n == "max-running") o.slurm.max_running = static_cast<int>(wholeNumber(opt, v, 0, 100000));
  else if (n == "sbatch-arg" || n == "sbatch-args") {
    // From --file a list arrives joined with commas: split before each option.
    std::size_t b = 0;
    while (b < v.size()) {
      std::size_t e = v.find(",-", b);
      if (e == std::string::npos) e = v.size();
      o.slurm.sbatch_args.push_back(v.substr(b, e - b));
      b = e + 1;
    }
  } else usageError("unknown option '--" + name + "'");
}

std::string duration(double s) {
  char buf[32];
  const long t = std::lround(std::max(0.0, s));
  if (t >= 3600) std::snprintf(buf, sizeof buf, "%ldh%02ldm", t / 3600, (t / 60) % 60);
  else std::snprintf(buf, sizeof buf, "%ldm%02lds", t / 60, t % 60);
  return buf;
}

void printStatus(const SweepStatus& st) {
  std::string line = "berm_sim sweep: [" + std::to_string(st.done) + "/" + std::to_string(st.total - st.skipped) +
                     " runs done";
  if (st.resumed) line += ", " + std::to_string(st.resumed) + " resumed";
  if (st.skipped) line += ", " + std::to_string(st.skipped) + " skipped above a passing speed";
  if (st.failed) line += ", " + std::to_string(st.failed) + " failed";
  line += "] ";
  if (!st.event.empty()) {
    line += st.event;
  } else {
    line += "running:";
    for (std::size_t i = 0; i < st.running.size(); ++i) line += (i ? "; " : " ") + st.running[i];
  }
  line += " | elapsed " + duration(st.elapsed_s);
  if (st.eta_s >= 0.0)
    line += st.eta_lower_bound ? ", ETA > " + duration(st.eta_s) + " (a run is past the mean run time)"
                               : ", ETA ~" + duration(st.eta_s);
  std::fprintf(stderr, "%s\n", line.c_str());
}

/// A critical velocity as the table shows it: the value and its bracket.
std::pair<std::string, std::string> criticalText(const CriticalVelocity& cv) {
  char v[64], br[96];
  if (cv.kind == CriticalVelocity::Kind::Interpolated) {
    std::snprintf(v, sizeof v, "%.1f", cv.kmh);
    std::snprintf(br, sizeof br, "between %g and %g", cv.lo_kmh, cv.hi_kmh);
  } else if (cv.kind == CriticalVelocity::Kind::BelowRange) {
    std::snprintf(v, sizeof v, "< %g", cv.kmh);
    std::snprintf(br, sizeof br, "passes at the lowest speed");
  } else {
    std::snprintf(v, sizeof v, "> %g", cv.kmh);
    std::snprintf(br, sizeof br, "above the maximum modelled speed");
  }
  return {v, br};
}

/// One line per configuration and criterion: the mean and the range over
/// the seeds, and how many seeds bracketed the critical velocity.
void printSpreads(const std::vector<CriticalRow>& rows) {
  std::printf("over the seeds (a seed above the range counts at its highest speed, below it at its lowest):\n");
  std::printf("%-18s %-4s %12s  %-17s %s\n", "configuration", "crit", "mean (km/h)", "min-max (km/h)", "seeds");
  std::set<std::string> shown;
  for (const CriticalRow& r : rows) {
    if (!shown.insert(r.config.key() + " " + r.criterion).second) continue;
    const SeedSpread& sp = r.spread;
    const std::string kind = sp.meanKind();
    char mean[48], range[48], seeds[160];
    std::snprintf(mean, sizeof mean, "%s%.1f", kind == "lower_bound" ? ">= " : kind == "upper_bound" ? "<= " : "",
                  sp.mean_kmh);
    std::snprintf(range, sizeof range, "%.1f-%.1f", sp.min_kmh, sp.max_kmh);
    if (sp.interpolated == sp.seeds)
      std::snprintf(seeds, sizeof seeds, "%zu, all interpolated", sp.seeds);
    else
      std::snprintf(seeds, sizeof seeds, "%zu, %zu interpolated, %zu above the range, %zu below it", sp.seeds,
                    sp.interpolated, sp.above, sp.below);
    std::printf("%-18s %-4s %12s  %-17s %s\n", r.config.key().c_str(), r.criterion.c_str(), mean, range, seeds);
  }
}

void printCritical(const std::vector<CriticalRow>& rows, const std::string& out_dir) {
  std::set<std::uint64_t> seeds;
  for (const CriticalRow& r : rows) seeds.insert(r.config.seed);
  const bool several = seeds.size() > 1;
  if (several)
    std::printf("%-18s %6s %-4s %14s  %s\n", "configuration", "seed", "crit", "v_c (km/h)", "bracket");
  else
    std::printf("%-18s %-4s %14s  %s\n", "configuration", "crit", "v_c (km/h)", "bracket");
  for (const CriticalRow& r : rows) {
    const auto text = criticalText(r.cv);
    if (several)
      std::printf("%-18s %6llu %-4s %14s  %s (%zu runs)\n", r.config.key().c_str(),
                  static_cast<unsigned long long>(r.config.seed), r.criterion.c_str(), text.first.c_str(),
                  text.second.c_str(), r.runs);
    else
      std::printf("%-18s %-4s %14s  %s (%zu runs)\n", r.config.key().c_str(), r.criterion.c_str(), text.first.c_str(),
                  text.second.c_str(), r.runs);
  }
  if (several) printSpreads(rows);
  std::printf("tables: %s/critical_velocities.csv, %s/results.csv\n", out_dir.c_str(), out_dir.c_str());
}

void drawCharts(const std::string& out_dir) {
  std::string script;
  try {
    script = packageFile("scripts/design_charts", "the design chart script");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "berm_sim sweep: no charts: %s\n", e.what());
    return;
  }
  const std::string cmd = "PATH=/usr/bin:$PATH python3 '" + script + "' '" + out_dir + "'";
  if (std::system(cmd.c_str()) != 0) std::fprintf(stderr, "berm_sim sweep: the design charts failed; run: %s\n", cmd.c_str());
}

/// The last lines of a log file, indented.
void printLogTail(const std::string& file, int lines) {
  std::FILE* f = std::fopen(file.c_str(), "r");
  if (!f) {
    std::fprintf(stderr, "    (no log: %s)\n", file.c_str());
    return;
  }
  std::vector<std::string> tail;
  char buf[1024];
  while (std::fgets(buf, sizeof buf, f)) {
    tail.emplace_back(buf);
    if (static_cast<int>(tail.size()) > lines) tail.erase(tail.begin());
  }
  std::fclose(f);
  for (const std::string& l : tail) std::fprintf(stderr, "    | %s%s", l.c_str(), l.back() == '\n' ? "" : "\n");
}

/// --collect: the tables and charts of what has finished; the exit status.
int collect(const SweepOptions& o) {
  const std::string& dir = o.spec.out_dir;
  const SweepCollection c = collectSweep(dir);
  if (!c.queue_error.empty())
    std::fprintf(stderr, "berm_sim sweep: warning: %s; tasks without a result are counted as not finished\n",
                 c.queue_error.c_str());
  std::fprintf(stderr, "berm_sim sweep: collected %zu finished runs in %s (%zu submitted to Slurm), %zu queued or running, %zu failed\n",
               c.runs.size(), dir.c_str(), c.submitted, c.in_flight.size(), c.failures.size());
  printCritical(c.critical, dir);
  if (!o.no_charts && !c.critical.empty()) drawCharts(dir);
  for (const std::string& f : c.in_flight) std::fprintf(stderr, "berm_sim sweep: not finished yet: %s\n", f.c_str());
  for (const SweepTaskFailure& f : c.failures) {
    std::fprintf(stderr, "berm_sim sweep: failed: %s: %s\n  log: %s\n", f.task.c_str(), f.message.c_str(), f.log.c_str());
    printLogTail(f.log, 5);
  }
  if (!c.failures.empty())
    std::fprintf(stderr, "berm_sim sweep: to run the failed runs again: berm_sim sweep --backend slurm --retry-failed "
                         "--out %s (with the options of the first submission)\n", dir.c_str());
  if (!c.failures.empty()) return 1;
  return c.in_flight.empty() ? 0 : 4;
}

std::string selfExecutable() {
  char buf[4096];
  const ssize_t n = ::readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return "";
  buf[n] = '\0';
  return buf;
}

int submit(SweepOptions& o) {
  SlurmSubmission sub;
  try {
    sub = submitSlurmSweep(o.spec, o.slurm);
  } catch (const std::invalid_argument& e) {
    usageError(e.what());
  } catch (const std::runtime_error& e) {
    if (dynamic_cast<const AssetError*>(&e)) throw;
    std::fprintf(stderr, "berm_sim sweep: %s\n", e.what());
    return 5;
  }
  const std::string& dir = o.spec.out_dir;
  std::fprintf(stderr, "berm_sim sweep: %zu runs finished already, %zu queued or running in earlier submissions, %zu failed earlier\n",
               sub.finished, sub.in_flight, sub.failed_before.size());
  for (const std::string& f : sub.failed_before)
    std::fprintf(stderr, "berm_sim sweep: not resubmitted (failed before; --retry-failed submits it): %s\n", f.c_str());
  if (sub.number == 0) {
    std::fprintf(stderr, "berm_sim sweep: nothing to submit\n");
  } else if (o.slurm.dry_run) {
    std::fprintf(stderr, "berm_sim sweep: dry run: %zu berm task(s) and %zu run task(s) written to %s (berms.sbatch, "
                         "runs.sbatch), nothing submitted\n", sub.berm_tasks.size(), sub.run_tasks.size(), sub.dir.c_str());
    return 0;
  } else {
    std::fprintf(stderr, "berm_sim sweep: submission %d: ", sub.number);
    if (!sub.berm_tasks.empty()) std::fprintf(stderr, "%zu berm task(s) as job %s, then ", sub.berm_tasks.size(), sub.berm_job.c_str());
    std::fprintf(stderr, "%zu run task(s) as job %s; scripts and logs in %s\n", sub.run_tasks.size(), sub.run_job.c_str(),
                 sub.dir.c_str());
  }
  if (!o.wait) {
    std::fprintf(stderr, "berm_sim sweep: when the tasks have ended: berm_sim sweep --collect --out %s\n", dir.c_str());
    return 0;
  }
  const auto t0 = std::chrono::steady_clock::now();
  int queue_errors = 0;  // in a row
  while (true) {
    const SweepCollection c = collectSweep(dir);
    if (!c.queue_error.empty()) {
      if (++queue_errors >= 10) {
        std::fprintf(stderr, "berm_sim sweep: %s (10 times in a row): stopped waiting; the tasks go on, collect later\n",
                     c.queue_error.c_str());
        return 5;
      }
    } else {
      queue_errors = 0;
    }
    if (c.in_flight.empty()) break;
    std::size_t running = 0;
    for (const std::string& f : c.in_flight) running += f.find(": RUNNING") != std::string::npos;
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::fprintf(stderr, "berm_sim sweep: [%zu runs finished, %zu failed] %zu tasks queued or running (%zu running) | waiting %s\n",
                 c.runs.size(), c.failures.size(), c.in_flight.size(), running, duration(el).c_str());
    std::this_thread::sleep_for(std::chrono::duration<double>(o.progress_interval));
  }
  return collect(o);
}

/// The sweep's first line on stderr; with --dry-run, its runs on stdout.
void announce(const SweepOptions& o, const std::vector<SweepConfig>& configs) {
  SweepSpec s = o.spec;
  // A folder made before seeds existed names its one seed's files without it.
  if (fileExists(s.out_dir + "/sweep.json")) s.unnamed_seed = readSweepFolder(s.out_dir).unnamed_seed;
  std::size_t total = 0;
  for (const SweepConfig& c : configs) total += sweepSpeeds(s, c.scenario).size();
  const std::size_t n_seeds = s.seeds.size(), n_configs = configs.size() / n_seeds;
  std::vector<std::uint64_t> sorted = s.seeds;
  std::sort(sorted.begin(), sorted.end());
  std::string seeds;
  for (std::uint64_t seed : sorted) seeds += (seeds.empty() ? "" : ",") + std::to_string(seed);
  std::fprintf(stderr, "berm_sim sweep: %zu configurations x %zu seed(s) (%s), %zu runs%s, resolution %s, ", n_configs,
               n_seeds, seeds.c_str(), total, o.backend == "slurm" ? "" : " at most", s.resolution.c_str());
  if (o.backend == "slurm")
    std::fprintf(stderr, "Slurm job arrays, %d thread(s) per run -> %s\n", s.threads_per_run, s.out_dir.c_str());
  else
    std::fprintf(stderr, "%d job(s) x %d thread(s) -> %s\n", s.jobs, s.threads_per_run, s.out_dir.c_str());
  if (!o.dry_run) return;
  for (const SweepConfig& c : configs) {
    std::printf("%s", c.key().c_str());
    if (n_seeds > 1) std::printf(" seed %llu", static_cast<unsigned long long>(c.seed));
    std::printf(":");
    for (double v : sweepSpeeds(s, c.scenario)) std::printf(" %g", v);
    std::printf(" km/h  (berm %s)\n", sweepBermFile(s, c).c_str());
  }
}

/// The options from --file and the command line, checked and (unless
/// --collect) expanded into `configs`; the sweep folder is the caller's to
/// check. False for --help.
bool readOptions(int argc, char** argv, SweepOptions& o, std::vector<SweepConfig>& configs) {
  if (!cli::parseOptions(argc, argv, sweepUsage(),
                         {"all-speeds", "retry-failed", "no-charts", "dry-run", "collect", "wait"},
                         [&](const std::string& n, const std::string& v) { setOption(o, n, v); }))
    return false;
  SweepSpec& s = o.spec;
  if (s.out_dir.empty()) s.out_dir = "sweeps/" + s.resolution;
  if (o.collect) {
    if (o.backend == "slurm" || o.wait || o.dry_run) usageError("--collect only reads the folder: no --backend slurm, --wait or --dry-run");
    return true;
  }
  if (o.backend == "local" && o.wait) usageError("--wait is for --backend slurm");
  if (o.backend == "slurm") {
    o.slurm.berm_sim = selfExecutable();
    try {
      validateSlurmOptions(o.slurm);
    } catch (const std::invalid_argument& e) {
      usageError(e.what());
    }
  }
  if (!o.jobs_set) {
    const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
    s.jobs = std::max(1, static_cast<int>(cores) / s.threads_per_run);
  }
  try {
    configs = sweepConfigs(s);
  } catch (const std::invalid_argument& e) {
    usageError(std::string(e.what()).substr(7));  // without "sweep: "
  }
  return true;
}

}  // namespace

bool checkSweepOptions(int argc, char** argv) {
  SweepOptions o;
  std::vector<SweepConfig> configs;
  return readOptions(argc, argv, o, configs);
}

int sweepCommand(int argc, char** argv) {
  SweepOptions o;
  std::vector<SweepConfig> configs;
  if (!readOptions(argc, argv, o, configs)) return 0;
  SweepSpec& s = o.spec;
  if (o.collect) return collect(o);
  if (o.backend == "slurm") {
    try {
      checkSlurmSweepFolder(s.out_dir);
    } catch (const std::invalid_argument& e) {
      usageError(e.what());
    }
  }
  // The sweep folder is checked before anything runs (a local dry run
  // writes nothing, so it is not made then).
  if (!o.dry_run || o.backend == "slurm") cli::requireWritableFolder("--out", s.out_dir, sweepUsage());
  announce(o, configs);
  if (o.dry_run) {
    if (o.backend != "slurm") return 0;
    o.slurm.dry_run = true;
  }

  if (o.backend == "slurm") return submit(o);

  const SweepOutcome out = runSweep(s, SweepBackend(), printStatus, o.progress_interval);
  printStatus(out.status);
  printCritical(out.critical, s.out_dir);
  if (!o.no_charts && !out.critical.empty()) drawCharts(s.out_dir);
  for (const std::string& f : out.failures) std::fprintf(stderr, "berm_sim sweep: failed: %s\n", f.c_str());
  return out.failures.empty() ? 0 : 1;
}

int sweepTaskCommand(int argc, char** argv) {
  const char* usage =
      "usage: berm_sim sweep-task TASK_LIST [INDEX]\n"
      "\n"
      "Does task INDEX (default: $SLURM_ARRAY_TASK_ID) of a task list that\n"
      "`berm_sim sweep --backend slurm` wrote: generates a berm file or runs one run\n"
      "into the sweep folder. The batch scripts run it; run it by hand to redo one task.\n"
      "Exit status: 0 it gave a result, 1 it failed (error.txt), 2 bad usage, 3 a\n"
      "rejected task list.\n";
  std::vector<std::string> args;  // TASK_LIST [INDEX]
  if (!cli::parseOptions(
          argc, argv, usage, {},
          [&](const std::string& n, const std::string&) { cli::usageError("unknown option '--" + n + "'", usage); },
          [&](const std::string& a) { args.push_back(a); }))
    return 0;
  if (args.empty() || args.size() > 2) cli::usageError("sweep-task needs a task list and an index", usage);
  std::string index = args.size() == 2 ? args[1] : "";
  if (index.empty()) {
    const char* env = std::getenv("SLURM_ARRAY_TASK_ID");
    if (!env || !*env) cli::usageError("no INDEX and no SLURM_ARRAY_TASK_ID", usage);
    index = env;
  }
  if (index.find_first_not_of("0123456789") != std::string::npos || index.size() > 9)
    cli::usageError("INDEX must be a whole number, got '" + index + "'", usage);
  return runSweepTask(args[0], std::stol(index));
}

}  // namespace berm_sim
