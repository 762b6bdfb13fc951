// Sweeps (issue #5): the configurations of Table 9, critical velocities from a
// synthetic stopping curve, skipping above a passing speed, failed runs, and
// resuming after the sweep process was killed (SIGKILL) part way.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <dirent.h>
#include <fstream>
#include <set>
#include <string>
#include <thread>

#include "berm_sim/assets/asset_error.h"
#include "berm_sim/assets/output_files.h"
#include "berm_sim/core/world.h"
#include "berm_sim/study/sweep.h"
#include "sweep_fakes.h"

namespace berm_sim {
namespace {

SweepSpec smallSweep(const std::string& out) {
  SweepSpec s;
  s.scenarios = {"S1", "S2"};
  s.berms = {"tri", "tra1"};
  s.heights = {2.0, 3.0};
  s.speeds = {5, 10, 15, 20, 25, 30, 35, 40, 45, 50};
  s.jobs = 2;
  s.out_dir = out;
  return s;
}

TEST(Sweep, Table9Configurations) {
  SweepSpec s;
  s.out_dir = "unused";
  const std::vector<SweepConfig> c = sweepConfigs(s);
  // S1: Tri only; S2, S4: three geometries; S3: two angles x three; each at three heights.
  EXPECT_EQ(c.size(), 3u * (1 + 3 + 6 + 3));
  EXPECT_EQ(c.front().key(), "S1_tri_H2");
  EXPECT_EQ(c[3].key(), "S2_tri_H2");
  EXPECT_EQ(c[12].key(), "S3_b10_tri_H2");
  EXPECT_EQ(c.back().key(), "S4_tra2_H4");
  EXPECT_EQ(c.back().angle_deg, 0.0);
  EXPECT_EQ(sweepSpeeds(s, "S1"), (std::vector<double>{5, 10, 15, 20, 25, 30}));
  EXPECT_EQ(sweepSpeeds(s, "S2").size(), 13u);  // 10-70 in 5 km/h steps
  EXPECT_EQ(sweepSpeeds(s, "S2").back(), 70.0);
  // S3 and S4 share the 60 m berm of a geometry; S1 and S2 the 30 m one.
  EXPECT_EQ(sweepBermFile(s, c[12]), "berms/tri_H2_L60.berm");
  EXPECT_EQ(c[30].key(), "S4_tri_H2");
  EXPECT_EQ(sweepBermFile(s, c[30]), sweepBermFile(s, c[12]));
  EXPECT_EQ(sweepBermFile(s, c.front()), sweepBermFile(s, c[3]));
  const ScenarioSpec r = sweepRunSpec(s, c[12], 25);
  EXPECT_EQ(r.scenario, "S3");
  EXPECT_EQ(r.angle_deg, 10.0);
  EXPECT_EQ(r.berm.length, 60.0);
  EXPECT_EQ(r.psd_scale, kCoarsePsdScale);
  EXPECT_EQ(r.berm_file, "unused/berms/tri_H2_L60.berm");

  SweepSpec bad = s;
  bad.scenarios = {"S5"};
  EXPECT_THROW(sweepConfigs(bad), std::invalid_argument);
  bad = s;
  bad.heights = {-1};
  EXPECT_THROW(sweepConfigs(bad), std::invalid_argument);
  bad = s;
  bad.speeds = {250};
  EXPECT_THROW(sweepConfigs(bad), std::invalid_argument);
  bad = s;
  bad.s3_angles = {95};
  EXPECT_THROW(sweepConfigs(bad), std::invalid_argument);
}

TEST(Sweep, CriticalVelocitiesFromASyntheticCurveAndSkipsAbovePassing) {
  const std::string out = tempDir();
  FakeBackend fake;
  // One job: with more, a run in flight when a lower speed passes still
  // finishes (harmless: the first crossing counts), so the count varies.
  SweepSpec spec = smallSweep(out);
  spec.jobs = 1;
  const SweepOutcome o = runSweep(spec, fake.backend());
  EXPECT_TRUE(o.failures.empty());
  // Four berms: tri and tra1, H 2 and 3 (S1 and S2 share them).
  EXPECT_EQ(fake.berms.load(), 4);
  ASSERT_EQ(o.critical.size(), 4u * 1 + 4u * 2);  // S1: C1 only
  for (const CriticalRow& r : o.critical) {
    // The curve is linear, so the interpolation is exact:
    // v_c = (line - x0) / slope.
    const double expect = (r.line_x_m - kX0) / slope(r.config.berm == "tri" ? "Tri" : "Tra1");
    SCOPED_TRACE(r.config.key() + " " + r.criterion);
    ASSERT_EQ(r.cv.kind, CriticalVelocity::Kind::Interpolated);
    EXPECT_NEAR(r.cv.kmh, expect, 1e-9);
    EXPECT_LE(r.cv.lo_kmh, expect);
    EXPECT_GE(r.cv.hi_kmh, expect);
    EXPECT_EQ(r.max_modelled_kmh, 50.0);
  }
  // Nothing above a configuration's first pass of its last line was run:
  // runs per configuration = speeds up to and including that pass.
  std::size_t expect_runs = 0;
  for (const SweepConfig& c : sweepConfigs(smallSweep(out))) {
    const BermGeometry g = bermGeometry(c.berm == "tri" ? "Tri" : "Tra1", c.height_m, 30);
    const CriteriaLines l = criteriaLines(g, c.scenario);
    const double last = l.c2_applies ? l.c2_x : l.c1_x;
    for (double v : smallSweep(out).speeds) {
      ++expect_runs;
      if (kX0 + slope(g.type) * v >= last) break;
    }
  }
  EXPECT_EQ(static_cast<std::size_t>(fake.runs.load()), expect_runs);
  EXPECT_EQ(o.runs.size(), expect_runs);
  EXPECT_EQ(o.status.skipped, o.status.total - expect_runs);
  EXPECT_EQ(countResults(out + "/runs"), expect_runs);
  // The tables were written.
  EXPECT_TRUE(fileExists(out + "/critical_velocities.csv"));
  EXPECT_TRUE(fileExists(out + "/results.csv"));
  // A result reads back as written.
  const SweepRunSummary back = readRunSummary(out + "/runs/S2_tra1_H3_20kmh/result.json");
  EXPECT_EQ(back.config.key(), "S2_tra1_H3");
  EXPECT_NEAR(back.max_wheel_pos_m, kX0 + 0.15 * 20, 1e-6);
  EXPECT_TRUE(back.c2_applies);
  EXPECT_FALSE(readRunSummary(out + "/runs/S1_tri_H2_10kmh/result.json").c2_applies);

  // A second sweep over the same folder runs nothing.
  FakeBackend again;
  const SweepOutcome o2 = runSweep(spec, again.backend());
  EXPECT_EQ(again.runs.load(), 0);
  EXPECT_EQ(again.berms.load(), 0);
  EXPECT_EQ(o2.status.resumed, expect_runs);
  ASSERT_EQ(o2.critical.size(), o.critical.size());
  // (result.json keeps 6 significant digits.)
  for (std::size_t i = 0; i < o.critical.size(); ++i) EXPECT_NEAR(o2.critical[i].cv.kmh, o.critical[i].cv.kmh, 1e-3);

  // Other shared settings in the same folder are refused.
  SweepSpec other = smallSweep(out);
  other.resolution = "full";
  EXPECT_THROW(runSweep(other, again.backend()), AssetError);
  std::system(("rm -rf '" + out + "'").c_str());
}

/// smallSweep with one configuration: S2 on the Tri H = 2 m berm.
SweepSpec oneConfigSweep(const std::string& out) {
  SweepSpec s = smallSweep(out);
  s.scenarios = {"S2"};
  s.berms = {"tri"};
  s.heights = {2.0};
  return s;
}

TEST(Sweep, TheStatusShowsWhereABermGenerationIs) {
  const std::string out = tempDir();
  SweepSpec s = oneConfigSweep(out);
  s.jobs = 1;
  FakeBackend fake;
  fake.berm_delay_ms = 600;  // many status lines at 0.02 s apart
  std::vector<std::string> seen;
  const SweepOutcome o = runSweep(s, fake.backend(), [&](const SweepStatus& st) {
    for (const std::string& r : st.running) seen.push_back(r);
  }, 0.02);
  EXPECT_TRUE(o.failures.empty());
  EXPECT_EQ(fake.berms.load(), 1);
  bool found = false;
  for (const std::string& r : seen) found = found || r == "berms/tri_H2_L30.berm: generating, relaxing 0.50 s";
  EXPECT_TRUE(found) << (seen.empty() ? std::string("no status lines") : seen.front());
  std::system(("rm -rf '" + out + "'").c_str());
}

TEST(Sweep, TheEtaCountsWhatTheRunsInFlightHaveLeft) {
  bool lower = true;
  // 3 pending at 100 s, runs in flight at 30 s and 80 s: (300 + 70 + 20) / 2.
  EXPECT_DOUBLE_EQ(sweepEtaSeconds(100.0, 3, {30.0, 80.0}, 2, &lower), 195.0);
  EXPECT_FALSE(lower);
  // The last run, past the mean: its remainder is unknown, so the ETA is a
  // lower bound that does not stand still at half a mean run.
  EXPECT_DOUBLE_EQ(sweepEtaSeconds(100.0, 0, {250.0}, 2, &lower), 0.0);
  EXPECT_TRUE(lower);
  EXPECT_DOUBLE_EQ(sweepEtaSeconds(100.0, 1, {40.0, 120.0}, 2, &lower), 80.0);
  EXPECT_TRUE(lower);
  EXPECT_DOUBLE_EQ(sweepEtaSeconds(100.0, 0, {}, 2, &lower), 0.0);
  EXPECT_FALSE(lower);
}

TEST(Sweep, AFailedRunIsRecordedAndTheOthersGoOn) {
  const std::string out = tempDir();
  SweepSpec s = oneConfigSweep(out);
  s.all_speeds = true;
  FakeBackend fake;
  fake.fail_speed = 25;
  const SweepOutcome o = runSweep(s, fake.backend());
  ASSERT_EQ(o.failures.size(), 1u);
  EXPECT_NE(o.failures[0].find("S2_tri_H2_25kmh"), std::string::npos);
  EXPECT_NE(o.failures[0].find("fake blow-up"), std::string::npos);
  EXPECT_EQ(o.runs.size(), s.speeds.size() - 1);
  EXPECT_TRUE(fileExists(out + "/runs/S2_tri_H2_25kmh/error.txt"));
  EXPECT_FALSE(fileExists(out + "/runs/S2_tri_H2_25kmh/result.json"));
  // Resuming keeps the failure unless asked to retry.
  FakeBackend again;
  EXPECT_EQ(runSweep(s, again.backend()).failures.size(), 1u);
  EXPECT_EQ(again.runs.load(), 0);
  s.retry_failed = true;
  const SweepOutcome o3 = runSweep(s, again.backend());
  EXPECT_TRUE(o3.failures.empty());
  EXPECT_EQ(again.runs.load(), 1);
  EXPECT_EQ(o3.runs.size(), s.speeds.size());
  std::system(("rm -rf '" + out + "'").c_str());
}

TEST(Sweep, ABermMadeAnotherWayStopsTheResumedSweepBeforeItRuns) {
  const std::string out = tempDir();
  SweepSpec s = oneConfigSweep(out);
  s.all_speeds = true;
  s.speeds = {10, 20};
  FakeBackend fake;
  fake.fail_speed = 20;
  const SweepOutcome first = runSweep(s, fake.backend());
  ASSERT_EQ(first.runs.size(), 1u);
  ASSERT_EQ(first.failures.size(), 1u);
  const std::string failed = out + "/runs/S2_tri_H2_20kmh/error.txt";
  ASSERT_TRUE(fileExists(failed));
  // An update changed how berms are made (the fake's check refuses another
  // marker).
  writeFileAtomically(out + "/berms/tri_H2_L30.berm", "fake berm Tra1\n");
  // Nothing left to run on it: the same sweep again is not refused.
  FakeBackend again;
  EXPECT_EQ(runSweep(s, again.backend()).failures.size(), 1u);
  EXPECT_EQ(again.runs.load(), 0);
  // A retry or a new speed would run on it: refused before anything changes.
  const auto refused = [&](const SweepSpec& spec) {
    try {
      runSweep(spec, again.backend());
      ADD_FAILURE() << "the sweep ran on a berm made another way";
    } catch (const AssetError& e) {
      EXPECT_NE(std::string(e.what()).find("tri_H2_L30.berm"), std::string::npos) << e.what();
    }
  };
  SweepSpec retry = s;
  retry.retry_failed = true;
  refused(retry);
  EXPECT_TRUE(fileExists(failed));  // the failure record is kept
  SweepSpec more = s;
  more.speeds = {10, 20, 30};
  refused(more);
  EXPECT_EQ(again.runs.load(), 0);
  EXPECT_EQ(again.berms.load(), 0);
  EXPECT_FALSE(fileExists(out + "/runs/S2_tri_H2_30kmh/result.json"));
  EXPECT_FALSE(fileExists(out + "/runs/S2_tri_H2_30kmh/error.txt"));
  // A run started on its own (a Slurm array task) records the refusal.
  const SweepRunOutcome one = executeSweepRun(more, sweepConfigs(more)[0], 30, again.backend());
  EXPECT_FALSE(one.ok);
  EXPECT_NE(one.error.find("other parameters"), std::string::npos) << one.error;
  EXPECT_EQ(again.runs.load(), 0);
  std::system(("rm -rf '" + out + "'").c_str());
}

TEST(Sweep, ResumesAfterTheProcessIsKilled) {
  const std::string out = tempDir();
  SweepSpec s = smallSweep(out);
  s.all_speeds = true;  // 8 configurations x 10 speeds = 80 runs
  const std::size_t total = 80;
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    FakeBackend slow;
    slow.delay_ms = 40;
    try {
      runSweep(s, slow.backend());
    } catch (...) {
    }
    ::_exit(0);
  }
  // Kill it once some, but far from all, runs are written.
  const auto t0 = std::chrono::steady_clock::now();
  while (countResults(out + "/runs") < 10 &&
         std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60))
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  const std::size_t before = countResults(out + "/runs");
  ASSERT_GE(before, 10u);
  ASSERT_LT(before, total);

  // The resumed sweep runs exactly the missing ones and every result is whole.
  FakeBackend resume;
  const SweepOutcome o = runSweep(s, resume.backend());
  EXPECT_EQ(static_cast<std::size_t>(resume.runs.load()), total - before);
  EXPECT_EQ(o.status.resumed, before);
  EXPECT_EQ(o.runs.size(), total);
  EXPECT_TRUE(o.failures.empty());
  EXPECT_EQ(countResults(out + "/runs"), total);
  for (const SweepRunSummary& r : o.runs)
    EXPECT_NEAR(r.max_wheel_pos_m, kX0 + slope(r.config.berm == "tri" ? "Tri" : "Tra1") * r.speed_kmh, 1e-6);
  std::system(("rm -rf '" + out + "'").c_str());
}

}  // namespace
}  // namespace berm_sim
