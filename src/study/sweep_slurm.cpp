#include "berm_sim/study/sweep_slurm.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <stdexcept>

#include "berm_sim/assets/asset_error.h"
#include "berm_sim/assets/output_files.h"
#include "berm_sim/assets/yaml_util.h"
#include "berm_sim/study/fill_progress.h"

namespace berm_sim {

namespace fs = std::filesystem;

CommandResult runExternalCommand(const std::vector<std::string>& argv) {
  CommandResult r;
  if (argv.empty()) return r;
  int out_pipe[2], err_pipe[2];
  if (::pipe2(out_pipe, O_CLOEXEC) != 0) return r;
  if (::pipe2(err_pipe, O_CLOEXEC) != 0) {
    ::close(out_pipe[0]);
    ::close(out_pipe[1]);
    return r;
  }
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  // Built before fork: the child only calls async-signal-safe functions.
  const std::string cannot = "cannot run '" + argv[0] + "'\n";
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::dup2(out_pipe[1], 1);
    ::dup2(err_pipe[1], 2);
    const int devnull = ::open("/dev/null", O_RDONLY);
    if (devnull >= 0) {
      ::dup2(devnull, 0);
      ::close(devnull);
    }
    ::execvp(args[0], args.data());
    if (::write(2, cannot.data(), cannot.size()) < 0) _exit(127);
    _exit(127);
  }
  ::close(out_pipe[1]);
  ::close(err_pipe[1]);
  if (pid < 0) {
    ::close(out_pipe[0]);
    ::close(err_pipe[0]);
    r.err = std::string("cannot fork: ") + std::strerror(errno);
    return r;
  }
  pollfd fds[2] = {{out_pipe[0], POLLIN, 0}, {err_pipe[0], POLLIN, 0}};
  std::string* sinks[2] = {&r.out, &r.err};
  int open_fds = 2;
  char buf[4096];
  while (open_fds > 0) {
    if (::poll(fds, 2, -1) < 0) {
      if (errno == EINTR) continue;
      // Cannot wait for output any more: stop the child rather than let it
      // block on a full pipe.
      ::kill(pid, SIGKILL);
      for (pollfd& f : fds)
        if (f.fd >= 0) ::close(f.fd);
      break;
    }
    for (int k = 0; k < 2; ++k) {
      if (fds[k].fd < 0 || !(fds[k].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      const ssize_t n = ::read(fds[k].fd, buf, sizeof buf);
      if (n > 0) {
        sinks[k]->append(buf, static_cast<std::size_t>(n));
      } else if (n == 0 || errno != EINTR) {
        ::close(fds[k].fd);
        fds[k].fd = -1;
        --open_fds;
      }
    }
  }
  int status = 0;
  pid_t w;
  while ((w = ::waitpid(pid, &status, 0)) < 0 && errno == EINTR) {
  }
  if (w < 0) {
    r.status = -1;
    r.err += std::string("cannot wait for '") + argv[0] + "': " + std::strerror(errno);
    return r;
  }
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  return r;
}

namespace {

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

std::string trim(std::string s) {
  const auto b = s.find_first_not_of(" \t\r\n"), e = s.find_last_not_of(" \t\r\n");
  return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}

/// Single-quoted for bash.
std::string shellQuote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string absolute(const std::string& path) { return fs::absolute(fs::path(path)).lexically_normal().string(); }

}  // namespace

void checkSlurmSweepFolder(const std::string& out_dir) {
  const std::string dir = absolute(out_dir);
  // The folder goes into #SBATCH lines and Slurm's filename patterns.
  if (dir.find_first_of(" \t\n'\"\\%") != std::string::npos)
    throw std::invalid_argument("--out: a Slurm sweep folder needs a path without spaces, quotes, backslashes or %, got '" +
                                dir + "'");
}

void validateSlurmOptions(const SlurmOptions& o) {
  auto plain = [](const std::string& what, const std::string& v) {
    for (char c : v)
      if (std::isspace(static_cast<unsigned char>(c)) || c == '\'' || c == '"' || c == '\\')
        throw std::invalid_argument(what + ": no spaces or quotes allowed, got '" + v + "'");
  };
  if (o.cpus_per_task < 0 || o.cpus_per_task > 1024) throw std::invalid_argument("--cpus-per-task must be 1-1024");
  if (!std::regex_match(o.mem, std::regex("[0-9]+[KMGT]?")))
    throw std::invalid_argument("--mem must be a size like 4G or 8000M (sbatch --mem), got '" + o.mem + "'");
  if (!std::regex_match(o.time, std::regex("([0-9]+-)?[0-9]+(:[0-9]+){0,2}")))
    throw std::invalid_argument("--time must be a time limit like 04:00:00 or 1-00:00:00 (sbatch --time), got '" + o.time +
                                "'");
  plain("--partition", o.partition);
  plain("--account", o.account);
  if (o.max_running < 0) throw std::invalid_argument("--max-running must be 0 (no limit) or more");
  for (const std::string& a : o.sbatch_args) {
    if (a.rfind("-", 0) != 0 || a.find('\n') != std::string::npos)
      throw std::invalid_argument("--sbatch-arg must be one sbatch option like --qos=long, got '" + a + "'");
    for (const char* own : {"--array", "--output", "--error", "--job-name", "--dependency", "--parsable", "--wrap", "-a",
                            "-o", "-e", "-J", "-d"})
      if (a.rfind(own, 0) == 0)
        throw std::invalid_argument(std::string("--sbatch-arg: berm_sim sets ") + own + " itself");
    // squeue, scontrol and scancel are asked without -M: one cluster only.
    if (a.rfind("--clusters", 0) == 0 || a.rfind("-M", 0) == 0)
      throw std::invalid_argument("--sbatch-arg: --clusters/-M is not supported (submit from the cluster's own login node)");
    if (a.find_first_of(" \t") != std::string::npos)
      throw std::invalid_argument("--sbatch-arg must be one sbatch option without spaces, got '" + a + "'");
  }
  if (o.berm_sim.empty() || o.berm_sim[0] != '/')
    throw std::invalid_argument("the berm_sim program for the tasks must be an absolute path, got '" + o.berm_sim + "'");
}

namespace {

// ---- task lists ----

/// A double-quoted YAML scalar.
std::string yamlQuote(const std::string& s) {
  std::string q = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') q += '\\';
    q += c;
  }
  return q + "\"";
}

std::string taskListYaml(const SweepSpec& spec, SweepTask::Kind kind, const std::vector<SweepTask>& tasks) {
  std::ostringstream o;
  o << "# berm_sim sweep task list, written by `berm_sim sweep --backend slurm`.\n"
    << "# Array task i does tasks[i]: berm_sim sweep-task <this file> i\n"
    << "out_dir: " << yamlQuote(spec.out_dir) << "\n"
    << "threads: " << spec.threads_per_run << "\n"
    << "kind: " << (kind == SweepTask::Kind::Berm ? "berm" : "run") << "\n"
    << "tasks:\n";
  for (const SweepTask& t : tasks) {
    o << "  - {scenario: " << scenarioName(t.config.scenario) << ", angle_deg: " << fmt(t.config.angle_deg)
      << ", berm: " << t.config.berm << ", height_m: " << fmt(t.config.height_m) << ", seed: " << t.config.seed;
    if (kind == SweepTask::Kind::Run) o << ", speed_kmh: " << fmt(t.speed_kmh);
    o << "}  # " << t.name(spec) << "\n";
  }
  return o.str();
}

struct TaskList {
  std::string file;
  SweepSpec spec;  // the folder's shared settings and threads
  SweepTask::Kind kind = SweepTask::Kind::Run;
  std::vector<SweepTask> tasks;
};

TaskList readTaskList(const std::string& file) {
  const YamlNode y = YamlNode::loadFile(file);
  if (!y.isMap()) throw AssetError(file, "", "not a task list (expected a YAML map)");
  y.checkKeys({"out_dir", "threads", "kind", "tasks"});
  TaskList t;
  t.file = file;
  t.spec = readSweepFolder(y.getString("out_dir"));
  t.spec.threads_per_run = y.getInt("threads");
  if (t.spec.threads_per_run < 1 || t.spec.threads_per_run > 256)
    throw AssetError(file, "threads", "must be 1-256, got " + std::to_string(t.spec.threads_per_run));
  const std::string kind = y.getString("kind");
  if (kind != "berm" && kind != "run") throw AssetError(file, "kind", "must be berm or run, got '" + kind + "'");
  t.kind = kind == "berm" ? SweepTask::Kind::Berm : SweepTask::Kind::Run;
  for (const YamlNode& n : y.child("tasks").items()) {
    n.checkKeys({"scenario", "angle_deg", "berm", "height_m", "seed", "speed_kmh"});
    SweepTask task;
    task.kind = t.kind;
    try {
      task.config.scenario = parseScenario(n.getString("scenario"), true);
    } catch (const std::invalid_argument& e) {
      throw AssetError(file, n.path(), e.what());
    }
    task.config.angle_deg = n.getDouble("angle_deg");
    task.config.berm = n.getString("berm");
    task.config.height_m = n.getDouble("height_m");
    // A list written before seeds existed: the folder's one, unnamed seed.
    task.config.seed = t.spec.unnamed_seed;
    if (n.has("seed")) {
      try {
        task.config.seed = parseSweepSeed(n.getString("seed"));
      } catch (const std::invalid_argument& e) {
        throw AssetError(file, n.child("seed").path(), e.what());
      }
    }
    if (t.kind == SweepTask::Kind::Run) task.speed_kmh = n.getDouble("speed_kmh");
    // The same checks as a sweep's options.
    SweepSpec check = t.spec;
    check.scenarios = {task.config.scenario};
    check.berms = {task.config.berm};
    check.heights = {task.config.height_m};
    check.seeds = {task.config.seed};
    if (scenarioFacts(task.config.scenario).sweeps_angle) check.s3_angles = {task.config.angle_deg};
    if (t.kind == SweepTask::Kind::Run) check.speeds = {task.speed_kmh};
    try {
      sweepConfigs(check);
    } catch (const std::invalid_argument& e) {
      throw AssetError(file, n.path(), std::string(e.what()).substr(7));
    }
    t.tasks.push_back(task);
  }
  return t;
}

// ---- submissions in the folder ----

struct PastSubmission {
  int number = 0;
  std::string dir;
  std::string berm_job, run_job;
  std::vector<SweepTask> berm_tasks, run_tasks;
};

std::vector<PastSubmission> pastSubmissions(const std::string& out_dir) {
  std::vector<PastSubmission> out;
  const fs::path root = fs::path(out_dir) / "slurm" / "submissions";
  std::error_code ec;
  if (!fs::is_directory(root, ec)) return out;
  for (const fs::directory_entry& e : fs::directory_iterator(root, ec)) {
    const std::string name = e.path().filename().string();
    if (name.empty() || name.size() > 9 || name.find_first_not_of("0123456789") != std::string::npos) continue;
    PastSubmission p;
    p.number = std::stoi(name);
    p.dir = e.path().string();
    // Without jobs.txt the submission did not go through (sbatch failed).
    if (!fileExists(p.dir + "/jobs.txt")) continue;
    std::istringstream jobs(readTextFile(p.dir + "/jobs.txt"));
    std::string kind, id;
    while (jobs >> kind >> id) (kind == "berms" ? p.berm_job : p.run_job) = id;
    if (!p.berm_job.empty()) p.berm_tasks = readTaskList(p.dir + "/berms.tasks").tasks;
    if (!p.run_job.empty()) p.run_tasks = readTaskList(p.dir + "/runs.tasks").tasks;
    out.push_back(p);
  }
  std::sort(out.begin(), out.end(), [](const PastSubmission& a, const PastSubmission& b) { return a.number < b.number; });
  return out;
}

/// "<array job>_<task>" -> state, of every job in the queue (squeue -r).
std::map<std::string, std::string> queueStates(const CommandRunner& run) {
  const CommandResult r = run({"squeue", "--noheader", "--all", "--array", "--format=%F_%K %T"});
  if (r.status != 0)
    throw std::runtime_error("squeue failed (status " + std::to_string(r.status) + "): " + trim(r.err + " " + r.out) +
                             " (is Slurm reachable? SLURM_CONF?)");
  std::map<std::string, std::string> states;
  std::istringstream in(r.out);
  std::string key, state;
  while (in >> key >> state) states[key] = state;
  return states;
}

/// "<task>" -> "JobState exit" from scontrol, for an array job that may have
/// ended (kept for MinJobAge); empty when scontrol no longer knows it.
std::map<std::string, std::string> endedStates(const CommandRunner& run, const std::string& job) {
  std::map<std::string, std::string> out;
  const CommandResult r = run({"scontrol", "--oneliner", "show", "job", job});
  if (r.status != 0) return out;
  std::istringstream lines(r.out);
  std::string line;
  while (std::getline(lines, line)) {
    std::istringstream words(line);
    std::string w, task, state, exit_code;
    while (words >> w) {
      if (w.rfind("ArrayTaskId=", 0) == 0) task = w.substr(12);
      if (w.rfind("JobState=", 0) == 0) state = w.substr(9);
      if (w.rfind("ExitCode=", 0) == 0) exit_code = w.substr(9);
    }
    if (!task.empty()) out[task] = state + " (exit code " + exit_code + ")";
  }
  return out;
}

std::string logFile(const std::string& dir, const std::string& array, std::size_t i) {
  return dir + "/logs/" + array + "_" + std::to_string(i) + ".log";
}

std::string submitArray(const CommandRunner& run, const std::string& script, const std::vector<std::string>& after) {
  std::vector<std::string> argv{"sbatch", "--parsable"};
  if (!after.empty()) {
    std::string dep = "--dependency=afterany";
    for (const std::string& j : after) dep += ":" + j;
    argv.push_back(dep);
  }
  argv.push_back(script);
  const CommandResult r = run(argv);
  const std::string id = trim(r.out.substr(0, r.out.find(';')));
  if (r.status != 0 || id.empty() || id.find_first_not_of("0123456789") != std::string::npos)
    throw std::runtime_error("sbatch " + script + " failed (status " + std::to_string(r.status) +
                             "): " + trim(r.err + " " + r.out));
  return id;
}

bool sameConfig(const SweepConfig& a, const SweepConfig& b) { return a.key() == b.key(); }

/// The canonical order of configurations: scenario, angle, berm, height.
bool configLess(const SweepConfig& a, const SweepConfig& b) {
  auto berm_rank = [](const std::string& x) { return x == "tri" ? 0 : x == "tra1" ? 1 : 2; };
  if (a.scenario != b.scenario) return a.scenario < b.scenario;
  if (a.angle_deg != b.angle_deg) return a.angle_deg < b.angle_deg;
  if (a.berm != b.berm) return berm_rank(a.berm) < berm_rank(b.berm);
  return a.height_m < b.height_m;
}

}  // namespace

std::string SweepTask::name(const SweepSpec& spec) const {
  return kind == Kind::Berm ? sweepBermFile(spec, config) : sweepRunDir(spec, config, speed_kmh).substr(5);
}

std::string slurmBatchScript(const SlurmOptions& o, const std::string& job_name, const std::string& task_file,
                             std::size_t tasks, const std::string& log_pattern, int threads) {
  std::ostringstream s;
  s << "#!/bin/bash\n"
    << "# " << job_name << ": " << tasks << " array task(s) of " << task_file << "\n"
    << "# Written by `berm_sim sweep --backend slurm`; array task i runs\n"
    << "#   berm_sim sweep-task " << task_file << " i\n"
    << "#SBATCH --job-name=" << job_name << "\n"
    << "#SBATCH --array=0-" << tasks - 1;
  if (o.max_running > 0) s << "%" << o.max_running;
  s << "\n#SBATCH --ntasks=1\n"
    << "#SBATCH --cpus-per-task=" << (o.cpus_per_task > 0 ? o.cpus_per_task : threads) << "\n"
    << "#SBATCH --mem=" << o.mem << "\n"
    << "#SBATCH --time=" << o.time << "\n";
  if (!o.partition.empty()) s << "#SBATCH --partition=" << o.partition << "\n";
  if (!o.account.empty()) s << "#SBATCH --account=" << o.account << "\n";
  s << "#SBATCH --output=" << log_pattern << "\n";
  for (const std::string& a : o.sbatch_args) s << "#SBATCH " << a << "\n";
  s << "set -u\n"
    << "echo \"berm_sim sweep-task: job ${SLURM_ARRAY_JOB_ID:-?}_${SLURM_ARRAY_TASK_ID:-?} on $(hostname) at $(date -u "
       "+%FT%TZ)\"\n"
    << "exec " << shellQuote(o.berm_sim) << " sweep-task " << shellQuote(task_file) << " \"$SLURM_ARRAY_TASK_ID\"\n";
  return s.str();
}

SlurmSubmission submitSlurmSweep(const SweepSpec& spec_in, const SlurmOptions& options, const CommandRunner& run,
                                 const SweepBackend& backend) {
  SweepSpec spec = spec_in;
  validateSlurmOptions(options);
  spec.out_dir = absolute(spec.out_dir);
  checkSlurmSweepFolder(spec.out_dir);
  spec = claimSweepFolder(spec);

  // What earlier submissions still have queued or running.
  const std::vector<PastSubmission> past = pastSubmissions(spec.out_dir);
  const std::map<std::string, std::string> queue = queueStates(run);
  std::set<std::string> runs_in_flight;
  std::map<std::string, std::string> berm_job_in_flight;  // berm file -> job
  for (const PastSubmission& p : past) {
    for (std::size_t i = 0; i < p.run_tasks.size(); ++i)
      if (queue.count(p.run_job + "_" + std::to_string(i))) runs_in_flight.insert(p.run_tasks[i].name(spec));
    for (std::size_t i = 0; i < p.berm_tasks.size(); ++i)
      if (queue.count(p.berm_job + "_" + std::to_string(i))) berm_job_in_flight[p.berm_tasks[i].name(spec)] = p.berm_job;
  }

  SlurmSubmission sub;
  std::set<std::string> berms_listed, after_jobs;
  for (const SweepConfig& c : sweepConfigs(spec)) {
    bool any = false;
    for (double v : sweepSpeeds(spec, c.scenario)) {
      SweepTask t;
      t.config = c;
      t.speed_kmh = v;
      const std::string dir = spec.out_dir + "/" + sweepRunDir(spec, c, v);
      if (fileExists(dir + "/result.json")) {
        ++sub.finished;
      } else if (runs_in_flight.count(t.name(spec))) {
        ++sub.in_flight;
      } else if (fileExists(dir + "/error.txt") && !spec.retry_failed) {
        sub.failed_before.push_back(t.name(spec) + ": " + readTextFile(dir + "/error.txt"));
      } else {
        sub.run_tasks.push_back(t);
        any = true;
      }
    }
    const std::string berm = sweepBermFile(spec, c);
    if (!any || berms_listed.count(berm)) continue;
    if (fileExists(spec.out_dir + "/" + berm)) {
      checkSweepBerm(spec, c, backend);
      continue;
    }
    berms_listed.insert(berm);
    if (berm_job_in_flight.count(berm)) {
      after_jobs.insert(berm_job_in_flight[berm]);
    } else {
      SweepTask b;
      b.kind = SweepTask::Kind::Berm;
      b.config = c;
      sub.berm_tasks.push_back(b);
    }
  }
  if (sub.run_tasks.empty()) return sub;

  int number = 1;
  for (const PastSubmission& p : past) number = std::max(number, p.number + 1);
  // A folder left by a submission that failed is reused.
  sub.number = number;
  sub.dir = spec.out_dir + "/slurm/submissions/" + std::to_string(number);
  makeDirectories(sub.dir + "/logs");
  for (int k = 0; k < 2; ++k) {
    const bool berms = k == 0;
    const std::vector<SweepTask>& tasks = berms ? sub.berm_tasks : sub.run_tasks;
    if (tasks.empty()) continue;
    const std::string base = sub.dir + (berms ? "/berms" : "/runs");
    writeFileAtomically(base + ".tasks", taskListYaml(spec, berms ? SweepTask::Kind::Berm : SweepTask::Kind::Run, tasks));
    writeFileAtomically(base + ".sbatch",
                        slurmBatchScript(options, berms ? "berm_sim_berms" : "berm_sim_runs", base + ".tasks",
                                         tasks.size(), sub.dir + (berms ? "/logs/berms_%a.log" : "/logs/runs_%a.log"),
                                         spec.threads_per_run));
  }
  if (options.dry_run) return sub;
  if (!sub.berm_tasks.empty()) {
    sub.berm_job = submitArray(run, sub.dir + "/berms.sbatch", {});
    after_jobs.insert(sub.berm_job);
  }
  try {
    sub.run_job = submitArray(run, sub.dir + "/runs.sbatch", std::vector<std::string>(after_jobs.begin(), after_jobs.end()));
  } catch (const std::exception&) {
    // Take the berm array back: the submission did not go through.
    if (!sub.berm_job.empty()) run({"scancel", sub.berm_job});
    throw;
  }
  std::string jobs;
  if (!sub.berm_job.empty()) jobs += "berms " + sub.berm_job + "\n";
  jobs += "runs " + sub.run_job + "\n";
  try {
    writeFileAtomically(sub.dir + "/jobs.txt", jobs);
  } catch (const std::exception&) {
    // Unrecorded arrays would be submitted again: take them back.
    run({"scancel", sub.run_job});
    if (!sub.berm_job.empty()) run({"scancel", sub.berm_job});
    throw;
  }
  return sub;
}

SweepCollection collectSweep(const std::string& out_dir_in, const CommandRunner& run) {
  const std::string out_dir = absolute(out_dir_in);
  const SweepSpec spec = readSweepFolder(out_dir);
  SweepCollection col;

  // Every finished run in the folder, local or not.
  std::error_code ec;
  std::vector<std::string> files;
  for (const fs::directory_entry& e : fs::directory_iterator(fs::path(out_dir) / "runs", ec))
    if (fileExists((e.path() / "result.json").string())) files.push_back((e.path() / "result.json").string());
  std::map<Scenario, double> top_speed;
  for (const std::string& f : files) {
    col.runs.push_back(readRunSummary(f));
    col.runs.back().config.seed = sweepRunSeed(spec, col.runs.back().run);
    double& top = top_speed[col.runs.back().config.scenario];
    top = std::max(top, col.runs.back().speed_kmh);
  }
  std::sort(col.runs.begin(), col.runs.end(), [](const SweepRunSummary& a, const SweepRunSummary& b) {
    if (!sameConfig(a.config, b.config)) return configLess(a.config, b.config);
    if (a.config.seed != b.config.seed) return a.config.seed < b.config.seed;
    return a.speed_kmh < b.speed_kmh;
  });

  const std::vector<PastSubmission> past = pastSubmissions(out_dir);
  std::map<std::string, std::string> queue;
  bool queue_known = true;
  try {
    queue = queueStates(run);
  } catch (const std::runtime_error& e) {
    queue_known = false;
    col.queue_error = e.what();
  }
  // The latest submission of each task decides how it stands.
  struct Latest {
    const PastSubmission* sub;
    std::size_t index;
    bool berm;
    SweepTask task;
  };
  std::map<std::string, Latest> latest;
  std::vector<std::string> order;
  for (const PastSubmission& p : past) {
    for (int k = 0; k < 2; ++k) {
      const std::vector<SweepTask>& tasks = k == 0 ? p.berm_tasks : p.run_tasks;
      for (std::size_t i = 0; i < tasks.size(); ++i) {
        const std::string name = tasks[i].name(spec);
        if (!latest.count(name)) order.push_back(name);
        latest[name] = {&p, i, k == 0, tasks[i]};
        if (k == 1) top_speed[tasks[i].config.scenario] = std::max(top_speed[tasks[i].config.scenario], tasks[i].speed_kmh);
      }
    }
  }
  std::map<std::string, std::map<std::string, std::string>> ended;  // job -> task -> state
  for (const std::string& name : order) {
    const Latest& l = latest[name];
    const std::string& job = l.berm ? l.sub->berm_job : l.sub->run_job;
    const std::string log = logFile(l.sub->dir, l.berm ? "berms" : "runs", l.index);
    const std::string task_id = job + "_" + std::to_string(l.index);
    std::string result_file, error_file;
    if (l.berm) {
      result_file = out_dir + "/" + name;
    } else {
      ++col.submitted;
      result_file = out_dir + "/runs/" + name + "/result.json";
      error_file = out_dir + "/runs/" + name + "/error.txt";
    }
    if (fileExists(result_file)) continue;
    if (queue.count(task_id)) {
      col.in_flight.push_back(name + ": " + queue.at(task_id) + " (job " + task_id + ")");
      continue;
    }
    if (!error_file.empty() && fileExists(error_file)) {
      col.failures.push_back({name, readTextFile(error_file), log});
      continue;
    }
    if (!queue_known) {
      // Not known to have ended: do not call it failed.
      col.in_flight.push_back(name + ": state unknown, squeue failed (job " + task_id + ")");
      continue;
    }
    if (!ended.count(job)) ended[job] = endedStates(run, job);
    const auto st = ended[job].find(std::to_string(l.index));
    std::string msg = "array task " + task_id + " ";
    msg += st != ended[job].end() ? "ended " + st->second + " without a result" : "is no longer queued and left no result";
    col.failures.push_back({name, msg, log});
  }
  col.critical = criticalVelocities(col.runs, [&top_speed](Scenario sc) {
    const auto it = top_speed.find(sc);
    return it == top_speed.end() ? 0.0 : it->second;
  });
  writeFileAtomically(out_dir + "/results.csv", resultsCsv(col.runs));
  writeFileAtomically(out_dir + "/critical_velocities.csv", criticalVelocitiesCsv(col.critical));
  return col;
}

int runSweepTask(const std::string& task_file, long index, const SweepBackend& backend, double progress_interval_s) {
  const TaskList list = readTaskList(task_file);
  if (index < 0 || index >= static_cast<long>(list.tasks.size()))
    throw AssetError(task_file, "tasks", "has " + std::to_string(list.tasks.size()) + " tasks, no task " +
                                             std::to_string(index));
  const SweepTask& t = list.tasks[static_cast<std::size_t>(index)];
  const SweepSpec& spec = list.spec;
  const std::string name = t.name(spec);
  if (t.kind == SweepTask::Kind::Berm) {
    if (fileExists(spec.out_dir + "/" + name)) {
      std::printf("berm_sim sweep-task: %s exists already\n", name.c_str());
      return 0;
    }
    std::printf("berm_sim sweep-task: generating %s\n", name.c_str());
    std::fflush(stdout);
    try {
      FillProgressPrinter printer("berm_sim sweep-task: " + name, progress_interval_s, stdout);
      const std::size_t n = makeSweepBerm(spec, t.config, backend, std::ref(printer));
      std::printf("berm_sim sweep-task: %s: %zu particles\n", name.c_str(), n);
      return 0;
    } catch (const std::exception& e) {
      std::printf("berm_sim sweep-task: %s failed: %s\n", name.c_str(), e.what());
      return 1;
    }
  }
  const std::string dir = spec.out_dir + "/" + sweepRunDir(spec, t.config, t.speed_kmh);
  if (fileExists(dir + "/result.json")) {
    std::printf("berm_sim sweep-task: %s has a result already\n", name.c_str());
    return 0;
  }
  // A retried run: its old error is no longer its state.
  std::remove((dir + "/error.txt").c_str());
  std::printf("berm_sim sweep-task: running %s (%s, %d thread(s), at most %g s simulated)\n", name.c_str(),
              spec.resolution.c_str(), spec.threads_per_run, spec.max_time_s);
  std::fflush(stdout);
  auto last = std::chrono::steady_clock::now();
  const SweepRunOutcome o = executeSweepRun(spec, t.config, t.speed_kmh, backend, [&](double sim_t) {
    const auto now = std::chrono::steady_clock::now();
    if (std::chrono::duration<double>(now - last).count() < progress_interval_s) return;
    last = now;
    std::printf("berm_sim sweep-task: %s t %.2f s\n", name.c_str(), sim_t);
    std::fflush(stdout);
  });
  if (!o.ok) {
    std::printf("berm_sim sweep-task: %s failed: %s\n", name.c_str(), o.error.c_str());
    return 1;
  }
  const SweepRunSummary& r = o.summary;
  std::printf("berm_sim sweep-task: %s: %s, stop position %.2f m, %.0f s\n", name.c_str(),
              r.c2_applies && r.passed_c2 ? "passed C2" : r.passed_c1 ? "passed C1" : "held", r.max_wheel_pos_m, o.wall_s);
  return 0;
}

}  // namespace berm_sim
