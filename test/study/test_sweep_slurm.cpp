// Slurm sweeps (issue #8) against a stand-in for sbatch/squeue/scontrol that
// runs the array tasks in this process (runSweepTask) when told to: what is
// submitted, in which order and with which dependency; what is not submitted
// again (finished, queued, failed without --retry-failed); how collectSweep
// reports queued and failed tasks; a failed sbatch leaves no submission.
// The real thing, on a single-node Slurm: test/cluster/slurm_sweep.sh.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "berm_sim/assets/asset_error.h"
#include "berm_sim/study/sweep_slurm.h"
#include "sweep_fakes.h"

namespace berm_sim {
namespace {

std::string slurp(const std::string& file) {
  std::ifstream f(file);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

/// sbatch, squeue, scontrol and scancel, in memory.
struct FakeSlurm {
  struct Array {
    std::string id, script, tasks_file, dependency;
    std::size_t tasks = 0;
  };
  std::vector<Array> arrays;
  std::vector<std::vector<std::string>> calls;
  std::map<std::string, std::string> queue;   // "<job>_<i>" -> state
  std::map<std::string, std::string> ended;   // "<job>_<i>" -> state, as scontrol shows it
  int next_id = 100;
  int fail_sbatch_call = -1;  // this sbatch call (0, 1, ...) fails
  bool fail_squeue = false;
  int sbatch_calls = 0;

  CommandRunner runner() {
    return [this](const std::vector<std::string>& argv) { return call(argv); };
  }

  CommandResult call(const std::vector<std::string>& argv) {
    calls.push_back(argv);
    CommandResult r;
    r.status = 0;
    if (argv[0] == "sbatch") {
      if (sbatch_calls++ == fail_sbatch_call) {
        r.status = 1;
        r.err = "sbatch: error: Batch job submission failed: Invalid partition name specified";
        return r;
      }
      Array a;
      a.id = std::to_string(next_id++);
      a.script = argv.back();
      a.tasks_file = a.script.substr(0, a.script.size() - 7) + ".tasks";  // .sbatch -> .tasks
      for (const std::string& x : argv)
        if (x.rfind("--dependency=", 0) == 0) a.dependency = x.substr(13);
      std::istringstream in(slurp(a.tasks_file));
      std::string line;
      while (std::getline(in, line)) a.tasks += line.rfind("  - ", 0) == 0;
      for (std::size_t i = 0; i < a.tasks; ++i) queue[a.id + "_" + std::to_string(i)] = "PENDING";
      arrays.push_back(a);
      r.out = a.id + "\n";
    } else if (argv[0] == "squeue") {
      if (fail_squeue) {
        r.status = 1;
        r.err = "squeue: error: Socket timed out on send/recv operation";
        return r;
      }
      for (const auto& q : queue) r.out += q.first + " " + q.second + "\n";
    } else if (argv[0] == "scontrol") {
      const std::string job = argv.back();
      for (const auto& e : ended)
        if (e.first.rfind(job + "_", 0) == 0)
          r.out += "JobId=9 ArrayJobId=" + job + " ArrayTaskId=" + e.first.substr(job.size() + 1) +
                   " JobName=x JobState=" + e.second + " Reason=None ExitCode=0:15\n";
      if (r.out.empty()) r.status = 1;
    } else if (argv[0] == "scancel") {
      for (auto it = queue.begin(); it != queue.end();)
        it = it->first.rfind(argv[1] + "_", 0) == 0 ? queue.erase(it) : std::next(it);
    } else {
      r.status = 127;
    }
    return r;
  }

  /// Runs every queued task of array k, except those in `die` (they end
  /// TIMEOUT without writing anything).
  void runArray(std::size_t k, const SweepBackend& backend, const std::set<std::size_t>& die = {}) {
    const Array& a = arrays.at(k);
    for (std::size_t i = 0; i < a.tasks; ++i) {
      const std::string key = a.id + "_" + std::to_string(i);
      queue.erase(key);
      if (die.count(i)) {
        ended[key] = "TIMEOUT";
        continue;
      }
      ended[key] = runSweepTask(a.tasks_file, static_cast<long>(i), backend) == 0 ? "COMPLETED" : "FAILED";
    }
  }
};

SlurmOptions slurmOptions() {
  SlurmOptions o;
  o.berm_sim = "/opt/berm_sim/bin/berm_sim";
  o.mem = "2G";
  o.time = "01:30:00";
  return o;
}

SweepSpec oneConfig(const std::string& out) {
  SweepSpec s;
  s.scenarios = {Scenario::S2};
  s.berms = {"tri"};
  s.heights = {2.0};
  s.speeds = {10, 20, 30, 40, 50};
  s.out_dir = out;
  return s;
}

TEST(SweepSlurm, BatchScriptAsksForTheResources) {
  SlurmOptions o = slurmOptions();
  o.partition = "compute";
  o.account = "mine42";
  o.max_running = 8;
  o.sbatch_args = {"--qos=long", "--constraint=avx2"};
  const std::string s = slurmBatchScript(o, "berm_sim_runs", "/w/it's/runs.tasks", 12, "/w/logs/runs_%a.log", 3);
  EXPECT_EQ(s.rfind("#!/bin/bash\n", 0), 0u);
  for (const char* line : {"#SBATCH --array=0-11%8\n", "#SBATCH --cpus-per-task=3\n", "#SBATCH --mem=2G\n",
                           "#SBATCH --time=01:30:00\n", "#SBATCH --partition=compute\n", "#SBATCH --account=mine42\n",
                           "#SBATCH --output=/w/logs/runs_%a.log\n", "#SBATCH --qos=long\n",
                           "#SBATCH --constraint=avx2\n", "#SBATCH --job-name=berm_sim_runs\n"})
    EXPECT_NE(s.find(line), std::string::npos) << line << " missing in\n" << s;
  // The task list path is quoted for the shell, quote and all.
  EXPECT_NE(s.find("exec '/opt/berm_sim/bin/berm_sim' sweep-task '/w/it'\\''s/runs.tasks' \"$SLURM_ARRAY_TASK_ID\"\n"),
            std::string::npos)
      << s;
  o.cpus_per_task = 6;
  o.max_running = 0;
  o.partition.clear();
  const std::string t = slurmBatchScript(o, "x", "/w/runs.tasks", 1, "/w/l_%a.log", 3);
  EXPECT_NE(t.find("#SBATCH --array=0-0\n"), std::string::npos);
  EXPECT_NE(t.find("#SBATCH --cpus-per-task=6\n"), std::string::npos);
  EXPECT_EQ(t.find("--partition"), std::string::npos);
}

TEST(SweepSlurm, BadOptionsAreRefusedBeforeAnythingIsWritten) {
  const std::string dir = tempDir();
  FakeSlurm slurm;
  auto refused = [&](SlurmOptions o, const std::string& text) {
    try {
      submitSlurmSweep(oneConfig(dir + "/s"), o, slurm.runner());
      ADD_FAILURE() << "accepted, expected: " << text;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
    }
  };
  SlurmOptions o = slurmOptions();
  o.mem = "4 GB";
  refused(o, "--mem must be a size");
  o = slurmOptions();
  o.time = "two hours";
  refused(o, "--time must be a time limit");
  o = slurmOptions();
  o.sbatch_args = {"--array=0-3"};
  refused(o, "berm_sim sets --array itself");
  o = slurmOptions();
  o.sbatch_args = {"qos=long"};
  refused(o, "one sbatch option");
  o = slurmOptions();
  o.partition = "a b";
  refused(o, "--partition: no spaces");
  o = slurmOptions();
  o.berm_sim = "build/berm_sim";
  refused(o, "absolute path");
  EXPECT_TRUE(slurm.calls.empty());
  EXPECT_FALSE(fileExists(dir + "/s/sweep.json"));
}

TEST(SweepSlurm, SubmitCollectAndResubmitOnlyWhatIsMissing) {
  const std::string dir = tempDir() + "/s";
  FakeBackend fake;
  FakeSlurm slurm;
  const SweepSpec spec = oneConfig(dir);

  const SlurmSubmission a = submitSlurmSweep(spec, slurmOptions(), slurm.runner());
  EXPECT_EQ(a.number, 1);
  ASSERT_EQ(slurm.arrays.size(), 2u);
  // The berm array first, the run array after it (afterany: a run whose berm
  // failed still starts, and fails naming the missing berm file).
  EXPECT_EQ(slurm.arrays[0].tasks, 1u);
  EXPECT_EQ(slurm.arrays[1].tasks, 5u);
  EXPECT_EQ(slurm.arrays[1].dependency, "afterany:" + slurm.arrays[0].id);
  EXPECT_EQ(a.berm_job, slurm.arrays[0].id);
  EXPECT_EQ(a.run_job, slurm.arrays[1].id);
  EXPECT_EQ(slurp(a.dir + "/jobs.txt"), "berms 100\nruns 101\n");

  // While it is queued, nothing is submitted again.
  const SlurmSubmission queued = submitSlurmSweep(spec, slurmOptions(), slurm.runner());
  EXPECT_EQ(queued.number, 0);
  EXPECT_EQ(queued.in_flight, 5u);
  EXPECT_EQ(slurm.arrays.size(), 2u);
  SweepCollection c = collectSweep(dir, slurm.runner());
  EXPECT_EQ(c.in_flight.size(), 6u);  // the berm task and the five runs
  EXPECT_EQ(c.runs.size(), 0u);
  EXPECT_EQ(c.submitted, 5u);

  // The berm, whose task logs its progress; then the runs, of which task 2
  // (30 km/h) dies.
  fake.berm_delay_ms = 1;
  testing::internal::CaptureStdout();
  slurm.runArray(0, fake.backend());
  const std::string berm_log = testing::internal::GetCapturedStdout();
  fake.berm_delay_ms = 0;
  EXPECT_EQ(fake.berms, 1);
  EXPECT_NE(berm_log.find("berm_sim sweep-task: berms/tri_H2_L30.berm: relaxing without the flanks 0.50 s"),
            std::string::npos)
      << berm_log;
  slurm.runArray(1, fake.backend(), {2});
  EXPECT_EQ(fake.runs, 4);
  c = collectSweep(dir, slurm.runner());
  EXPECT_TRUE(c.in_flight.empty());
  EXPECT_EQ(c.runs.size(), 4u);
  ASSERT_EQ(c.failures.size(), 1u);
  EXPECT_EQ(c.failures[0].task, "S2_tri_H2_30kmh");
  EXPECT_NE(c.failures[0].message.find("array task 101_2 ended TIMEOUT"), std::string::npos) << c.failures[0].message;
  EXPECT_EQ(c.failures[0].log, a.dir + "/logs/runs_2.log");
  EXPECT_NE(slurp(dir + "/results.csv").find("S2_tri_H2_40kmh"), std::string::npos);

  // Resubmitting submits that run alone, without a berm task or a dependency.
  const SlurmSubmission b = submitSlurmSweep(spec, slurmOptions(), slurm.runner(), fake.backend());
  EXPECT_EQ(b.number, 2);
  EXPECT_EQ(b.finished, 4u);
  ASSERT_EQ(b.run_tasks.size(), 1u);
  EXPECT_EQ(b.run_tasks[0].name(spec), "S2_tri_H2_30kmh");
  EXPECT_TRUE(b.berm_tasks.empty());
  ASSERT_EQ(slurm.arrays.size(), 3u);
  EXPECT_EQ(slurm.arrays[2].dependency, "");
  slurm.runArray(2, fake.backend());
  c = collectSweep(dir, slurm.runner());
  EXPECT_TRUE(c.failures.empty());
  EXPECT_EQ(c.runs.size(), 5u);
  // The same table as a local sweep of the same runs.
  SweepSpec local = spec;
  local.out_dir = tempDir();
  local.all_speeds = true;
  FakeBackend fake2;
  const SweepOutcome l = runSweep(local, fake2.backend());
  EXPECT_EQ(slurp(dir + "/critical_velocities.csv"), slurp(local.out_dir + "/critical_velocities.csv"));
  ASSERT_EQ(c.critical.size(), 2u);
  EXPECT_EQ(c.critical[0].cv.kind, CriticalVelocity::Kind::Interpolated);
  EXPECT_EQ(l.critical[0].cv.kmh, c.critical[0].cv.kmh);

  EXPECT_EQ(submitSlurmSweep(spec, slurmOptions(), slurm.runner(), fake.backend()).number, 0);  // nothing left

  // A berm made another way (an update changed how berms are made) stops a
  // submission that would run on it, before anything is submitted.
  writeFileAtomically(dir + "/berms/tri_H2_L30.berm", "fake berm Tra1\n");
  std::system(("rm -rf '" + dir + "/runs/S2_tri_H2_30kmh'").c_str());
  EXPECT_THROW(submitSlurmSweep(spec, slurmOptions(), slurm.runner(), fake.backend()), AssetError);
  EXPECT_EQ(slurm.arrays.size(), 3u);
}

TEST(SweepSlurm, WhenSqueueFailsNothingIsCalledFailedOrSubmitted) {
  const std::string dir = tempDir() + "/s";
  FakeSlurm slurm;
  const SweepSpec spec = oneConfig(dir);
  submitSlurmSweep(spec, slurmOptions(), slurm.runner());
  slurm.fail_squeue = true;
  const SweepCollection c = collectSweep(dir, slurm.runner());
  EXPECT_NE(c.queue_error.find("Socket timed out"), std::string::npos) << c.queue_error;
  EXPECT_TRUE(c.failures.empty());
  EXPECT_EQ(c.in_flight.size(), 6u);  // state unknown: not finished
  // A resubmission cannot tell what is queued: it refuses.
  EXPECT_THROW(submitSlurmSweep(spec, slurmOptions(), slurm.runner()), std::runtime_error);
  EXPECT_EQ(slurm.arrays.size(), 2u);
}

TEST(SweepSlurm, AFailedRunIsReportedAndRetriedOnlyWhenAsked) {
  const std::string dir = tempDir() + "/s";
  FakeBackend fake;
  fake.fail_speed = 20;  // a numerical blow-up: error.txt
  FakeSlurm slurm;
  SweepSpec spec = oneConfig(dir);
  submitSlurmSweep(spec, slurmOptions(), slurm.runner());
  slurm.runArray(0, fake.backend());
  slurm.runArray(1, fake.backend());
  EXPECT_EQ(slurm.ended["101_1"], "FAILED");
  const SweepCollection c = collectSweep(dir, slurm.runner());
  ASSERT_EQ(c.failures.size(), 1u);
  EXPECT_EQ(c.failures[0].task, "S2_tri_H2_20kmh");
  EXPECT_NE(c.failures[0].message.find("fake blow-up"), std::string::npos) << c.failures[0].message;
  EXPECT_FALSE(fileExists(dir + "/runs/S2_tri_H2_20kmh/result.json"));

  const SlurmSubmission again = submitSlurmSweep(spec, slurmOptions(), slurm.runner(), fake.backend());
  EXPECT_EQ(again.number, 0);
  ASSERT_EQ(again.failed_before.size(), 1u);
  EXPECT_NE(again.failed_before[0].find("S2_tri_H2_20kmh: "), std::string::npos);
  spec.retry_failed = true;
  const SlurmSubmission retry = submitSlurmSweep(spec, slurmOptions(), slurm.runner(), fake.backend());
  ASSERT_EQ(retry.run_tasks.size(), 1u);
  EXPECT_EQ(retry.run_tasks[0].speed_kmh, 20.0);
  fake.fail_speed = -1;
  slurm.runArray(2, fake.backend());
  EXPECT_TRUE(collectSweep(dir, slurm.runner()).failures.empty());
}

TEST(SweepSlurm, AFailedSbatchLeavesNoSubmission) {
  const std::string dir = tempDir() + "/s";
  FakeSlurm slurm;
  slurm.fail_sbatch_call = 1;  // the run array
  try {
    submitSlurmSweep(oneConfig(dir), slurmOptions(), slurm.runner());
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("Invalid partition name"), std::string::npos) << e.what();
  }
  // The berm array was taken back, and the folder records no submission.
  EXPECT_EQ(slurm.calls.back(), (std::vector<std::string>{"scancel", "100"}));
  EXPECT_TRUE(slurm.queue.empty());
  EXPECT_FALSE(fileExists(dir + "/slurm/submissions/1/jobs.txt"));
  EXPECT_EQ(collectSweep(dir, slurm.runner()).submitted, 0u);
  // The next submission goes through, in the same folder.
  const SlurmSubmission s = submitSlurmSweep(oneConfig(dir), slurmOptions(), slurm.runner());
  EXPECT_EQ(s.number, 1);
  EXPECT_EQ(s.run_tasks.size(), 5u);
}

TEST(SweepSlurm, ADryRunWritesTheScriptsAndSubmitsNothing) {
  const std::string dir = tempDir() + "/s";
  FakeSlurm slurm;
  SlurmOptions o = slurmOptions();
  o.dry_run = true;
  const SlurmSubmission d = submitSlurmSweep(oneConfig(dir), o, slurm.runner());
  EXPECT_EQ(d.number, 1);
  EXPECT_EQ(d.run_tasks.size(), 5u);
  EXPECT_TRUE(slurm.arrays.empty());
  EXPECT_NE(slurp(d.dir + "/runs.sbatch").find("#SBATCH --array=0-4\n"), std::string::npos);
  EXPECT_TRUE(fileExists(d.dir + "/berms.sbatch"));
  EXPECT_FALSE(fileExists(d.dir + "/jobs.txt"));
  // It does not count: the real submission takes its folder and all runs.
  const SlurmSubmission real = submitSlurmSweep(oneConfig(dir), slurmOptions(), slurm.runner());
  EXPECT_EQ(real.number, 1);
  EXPECT_EQ(real.run_tasks.size(), 5u);
  EXPECT_EQ(slurm.arrays.size(), 2u);
}

TEST(SweepSlurm, TaskListsAreChecked) {
  const std::string dir = tempDir() + "/s";
  FakeSlurm slurm;
  FakeBackend fake;
  const SlurmSubmission s = submitSlurmSweep(oneConfig(dir), slurmOptions(), slurm.runner());
  const std::string list = s.dir + "/runs.tasks";
  EXPECT_THROW(runSweepTask(list, 5, fake.backend()), AssetError);  // 5 tasks: 0-4
  EXPECT_THROW(runSweepTask(list, -1, fake.backend()), AssetError);
  // A run task before its berm exists fails and says so in error.txt.
  EXPECT_EQ(runSweepTask(list, 0, fake.backend()), 1);
  EXPECT_NE(slurp(dir + "/runs/S2_tri_H2_10kmh/error.txt").find("the berm file does not exist"), std::string::npos);
  std::string text = slurp(list);
  text.replace(text.find("scenario: S2"), 12, "scenario: S9");
  writeFileAtomically(dir + "/bad.tasks", text);
  try {
    runSweepTask(dir + "/bad.tasks", 0, fake.backend());
    ADD_FAILURE() << "accepted";
  } catch (const AssetError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown scenario 'S9'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(collectSweep(dir + "/nothing", slurm.runner()), AssetError);
}

TEST(SweepSlurm, SeedsInTheTaskListsAndTheCollectedTables) {
  const std::string dir = tempDir() + "/s";
  FakeBackend fake;
  FakeSlurm slurm;
  SweepSpec spec = oneConfig(dir);
  spec.speeds = {10, 20, 30};
  spec.seeds = {1, 2, 3};
  const SlurmSubmission sub = submitSlurmSweep(spec, slurmOptions(), slurm.runner());
  // A berm task per seed, a run task per seed and speed.
  ASSERT_EQ(sub.berm_tasks.size(), 3u);
  ASSERT_EQ(sub.run_tasks.size(), 9u);
  EXPECT_EQ(sub.berm_tasks[0].name(spec), "berms/tri_H2_L30.berm");
  EXPECT_EQ(sub.berm_tasks[2].name(spec), "berms/tri_H2_L30_s3.berm");
  EXPECT_EQ(sub.run_tasks[0].name(spec), "S2_tri_H2_10kmh");
  EXPECT_EQ(sub.run_tasks[5].name(spec), "S2_tri_H2_s2_30kmh");
  const std::string runs = slurp(sub.dir + "/runs.tasks");
  EXPECT_NE(runs.find("  - {scenario: S2, angle_deg: 90, berm: tri, height_m: 2, seed: 3, speed_kmh: 20}  # S2_tri_H2_s3_20kmh\n"),
            std::string::npos)
      << runs;
  EXPECT_NE(slurp(sub.dir + "/berms.tasks").find("height_m: 2, seed: 2}  # berms/tri_H2_L30_s2.berm\n"), std::string::npos);

  slurm.runArray(0, fake.backend());
  slurm.runArray(1, fake.backend());
  EXPECT_EQ(fake.berms, 3);
  EXPECT_EQ(fake.runs, 9);  // each on its seed's berm (the fake checks the marker)
  const SweepCollection c = collectSweep(dir, slurm.runner());
  EXPECT_TRUE(c.failures.empty());
  ASSERT_EQ(c.runs.size(), 9u);
  for (std::size_t i = 0; i < 9; ++i) {
    EXPECT_EQ(c.runs[i].config.seed, 1 + i / 3);
    EXPECT_NEAR(c.runs[i].max_wheel_pos_m, kX0 + 0.2 * c.runs[i].speed_kmh + seedShift(1 + i / 3), 1e-6);
  }
  // C1 (x = 0) by hand: seed 1 at 15, seed 2 at 12.5, seed 3 at 20 km/h.
  ASSERT_EQ(c.critical.size(), 6u);
  EXPECT_NEAR(c.critical[0].cv.kmh, 15.0, 1e-4);
  EXPECT_NEAR(c.critical[2].cv.kmh, 12.5, 1e-4);
  EXPECT_NEAR(c.critical[4].cv.kmh, 20.0, 1e-4);
  EXPECT_EQ(c.critical[4].config.seed, 3u);
  EXPECT_NEAR(c.critical[0].spread.mean_kmh, 47.5 / 3.0, 1e-4);
  EXPECT_NEAR(c.critical[0].spread.min_kmh, 12.5, 1e-4);
  EXPECT_NEAR(c.critical[0].spread.max_kmh, 20.0, 1e-4);
  // The same tables as a local sweep of the same runs.
  SweepSpec local = spec;
  local.out_dir = tempDir();
  local.all_speeds = true;
  FakeBackend fake2;
  runSweep(local, fake2.backend());
  EXPECT_EQ(slurp(dir + "/critical_velocities.csv"), slurp(local.out_dir + "/critical_velocities.csv"));
  EXPECT_EQ(slurp(dir + "/results.csv"), slurp(local.out_dir + "/results.csv"));  // the fake's wall_s is 0
  EXPECT_EQ(readCsv(dir + "/results.csv").size(), 9u);
  EXPECT_EQ(readCsv(dir + "/results.csv")[4].at("seed"), "2");
  EXPECT_EQ(readCsv(dir + "/results.csv")[4].at("run"), "S2_tri_H2_s2_20kmh");
  // Nothing left to submit.
  EXPECT_EQ(submitSlurmSweep(spec, slurmOptions(), slurm.runner(), fake.backend()).number, 0);

  // A task list written before seeds existed has no seed: its tasks are the
  // folder's unnamed seed (1). Task 3 (seed 2 at 10 km/h above) becomes seed 1's.
  std::string legacy = runs;
  for (std::size_t p; (p = legacy.find(", seed: ")) != std::string::npos;) legacy.erase(p, 9);
  writeFileAtomically(dir + "/legacy.tasks", legacy);
  std::system(("rm -rf '" + dir + "/runs/S2_tri_H2_10kmh'").c_str());
  EXPECT_EQ(runSweepTask(dir + "/legacy.tasks", 3, fake.backend()), 0);
  EXPECT_TRUE(fileExists(dir + "/runs/S2_tri_H2_10kmh/result.json"));
  EXPECT_EQ(fake.runs, 10);
}

}  // namespace
}  // namespace berm_sim
