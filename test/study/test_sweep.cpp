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
#include <map>
#include <set>
#include <string>
#include <thread>

#include "berm_sim/assets/asset_error.h"
#include "berm_sim/assets/output_files.h"
#include "berm_sim/core/world.h"
#include "berm_sim/study/sweep.h"
#include "berm_sim/study/sweep_slurm.h"
#include "sweep_fakes.h"

namespace berm_sim {
namespace {

SweepSpec smallSweep(const std::string& out) {
  SweepSpec s;
  s.scenarios = {Scenario::S1, Scenario::S2};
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
  EXPECT_EQ(sweepSpeeds(s, Scenario::S1), (std::vector<double>{5, 10, 15, 20, 25, 30}));
  EXPECT_EQ(sweepSpeeds(s, Scenario::S2).size(), 13u);  // 10-70 in 5 km/h steps
  EXPECT_EQ(sweepSpeeds(s, Scenario::S2).back(), 70.0);
  // S3 and S4 share the 60 m berm of a geometry; S1 and S2 the 30 m one.
  EXPECT_EQ(sweepBermFile(s, c[12]), "berms/tri_H2_L60.berm");
  EXPECT_EQ(c[30].key(), "S4_tri_H2");
  EXPECT_EQ(sweepBermFile(s, c[30]), sweepBermFile(s, c[12]));
  EXPECT_EQ(sweepBermFile(s, c.front()), sweepBermFile(s, c[3]));
  const ScenarioSpec r = sweepRunSpec(s, c[12], 25);
  EXPECT_EQ(r.scenario, Scenario::S3);
  EXPECT_EQ(r.angle_deg, 10.0);
  EXPECT_EQ(r.berm.length, 60.0);
  EXPECT_EQ(r.psd_scale, kCoarsePsdScale);
  EXPECT_EQ(r.berm_file, "unused/berms/tri_H2_L60.berm");

  SweepSpec bad = s;
  bad.scenarios = {Scenario::BackAnalysis};  // not one of the study's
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
  s.scenarios = {Scenario::S2};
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

// ---- seeds (issue #27, item 6) ----

/// S2 on Tri H 2 m at 10-30 km/h on seeds 1, 2 and 3 (given out of order).
SweepSpec seedSweep(const std::string& out) {
  SweepSpec s = oneConfigSweep(out);
  s.speeds = {10, 15, 20, 25, 30};
  s.seeds = {3, 1, 2};
  s.jobs = 1;
  return s;
}

// Tri H 2 m: C1 at x = 0 (no crest), C2 at half the base width, 2 / tan 40 deg.
const double kTriH2C2 = 2.0 / std::tan(40.0 * M_PI / 180.0);  // 2.383507 m

/// The critical velocities of seedSweep, by hand from the fake's stopping
/// position x = -3 + 0.2 v + shift (shift: seed 1 0, seed 2 +0.5 m, seed 3
/// -1 m), linear in v, so the interpolation is exact: v = (line + 3 - shift) / 0.2.
struct SeedExpect {
  std::uint64_t seed;
  const char* criterion;
  double kmh;
  const char* kind;
};
const SeedExpect kSeedExpect[] = {
    {1, "C1", 15.0, "interpolated"},
    {1, "C2", (kTriH2C2 + 3.0) / 0.2, "interpolated"},        // 26.9175, between 25 and 30
    {2, "C1", 12.5, "interpolated"},
    {2, "C2", (kTriH2C2 + 2.5) / 0.2, "interpolated"},        // 24.4175, between 20 and 25
    {3, "C1", 20.0, "interpolated"},
    {3, "C2", 30.0, "above_range"},                           // x(30) = 2.0 m, short of C2
};
// Over the seeds: C1 all bracketed; C2 seed 3 counted at 30 km/h, so the
// mean is a lower bound.
const double kC1Mean = (15.0 + 12.5 + 20.0) / 3.0;           // 15.8333
const double kC2Mean = ((kTriH2C2 + 3.0) / 0.2 + (kTriH2C2 + 2.5) / 0.2 + 30.0) / 3.0;  // 27.1117

double num(const std::map<std::string, std::string>& row, const std::string& key) {
  return std::stod(row.at(key));
}

/// Checks critical_velocities.csv of seedSweep against the hand values.
void expectSeedCriticalCsv(const std::string& file) {
  const auto rows = readCsv(file);
  ASSERT_EQ(rows.size(), 6u);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& r = rows[i];
    const SeedExpect& e = kSeedExpect[i];
    SCOPED_TRACE("row " + std::to_string(i + 1) + ": seed " + r.at("seed") + " " + r.at("criterion"));
    EXPECT_EQ(r.at("seed"), std::to_string(e.seed));
    EXPECT_EQ(r.at("criterion"), e.criterion);
    EXPECT_NEAR(num(r, "critical_kmh"), e.kmh, 1e-3);
    EXPECT_EQ(r.at("kind"), e.kind);
    EXPECT_EQ(r.at("seeds"), "3");
    const bool c1 = r.at("criterion") == "C1";
    EXPECT_NEAR(num(r, "mean_kmh"), c1 ? kC1Mean : kC2Mean, 1e-3);
    EXPECT_NEAR(num(r, "min_kmh"), c1 ? 12.5 : (kTriH2C2 + 2.5) / 0.2, 1e-3);
    EXPECT_NEAR(num(r, "max_kmh"), c1 ? 20.0 : 30.0, 1e-3);
    EXPECT_EQ(r.at("seeds_interpolated"), c1 ? "3" : "2");
    EXPECT_EQ(r.at("mean_kind"), c1 ? "interpolated" : "lower_bound");
    EXPECT_EQ(num(r, "max_modelled_kmh"), 30.0);
  }
}

std::string runName(std::uint64_t seed, double v, std::uint64_t unnamed = 1) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "S2_tri_H2%s_%gkmh",
                seed == unnamed ? "" : ("_s" + std::to_string(seed)).c_str(), v);
  return buf;
}

TEST(SweepSeeds, EachSeedOnItsBermWithItsCriticalVelocityAndTheSpread) {
  const std::string out = tempDir();
  FakeBackend fake;
  const SweepOutcome o = runSweep(seedSweep(out), fake.backend());
  EXPECT_TRUE(o.failures.empty()) << o.failures.front();
  // One berm per seed; seed 1's keeps the name of a sweep without seeds.
  EXPECT_EQ(fake.berms.load(), 3);
  EXPECT_EQ(readTextFile(out + "/berms/tri_H2_L30.berm"), "fake berm Tri");
  EXPECT_EQ(readTextFile(out + "/berms/tri_H2_L30_s2.berm"), "fake berm Tri seed 2");
  EXPECT_EQ(readTextFile(out + "/berms/tri_H2_L30_s3.berm"), "fake berm Tri seed 3");
  // Skipping is per seed: seed 2 passes C2 at 25 km/h (x = 2.5 m), so its
  // 30 km/h is skipped; seeds 1 (passes at 30) and 3 (never) run all five.
  EXPECT_EQ(fake.runs.load(), 14);
  EXPECT_EQ(o.status.skipped, 1u);
  EXPECT_EQ(o.status.total, 15u);
  EXPECT_TRUE(fileExists(out + "/runs/S2_tri_H2_30kmh/result.json"));
  EXPECT_FALSE(fileExists(out + "/runs/S2_tri_H2_s2_30kmh/result.json"));
  EXPECT_TRUE(fileExists(out + "/runs/S2_tri_H2_s2_25kmh/result.json"));
  EXPECT_TRUE(fileExists(out + "/runs/S2_tri_H2_s3_30kmh/result.json"));

  // results.csv: a seed column, each run's stopping position that of its seed.
  const std::string results = readTextFile(out + "/results.csv");
  EXPECT_EQ(results.substr(0, results.find('\n')),
            "run,scenario,angle_deg,berm,height_m,top_width_m,speed_kmh,resolution,particles,stopped,passed_c1,passed_c2,"
            "stop_position_m,c1_x_m,c2_x_m,max_wheel_x_m,max_climb_m,wall_s,seed,end_reason");
  const auto rows = readCsv(out + "/results.csv");
  ASSERT_EQ(rows.size(), 14u);
  std::map<std::string, int> per_seed;
  for (const auto& r : rows) {
    const std::uint64_t seed = std::stoull(r.at("seed"));
    const double v = num(r, "speed_kmh");
    ++per_seed[r.at("seed")];
    EXPECT_EQ(r.at("run"), runName(seed, v));
    EXPECT_NEAR(num(r, "stop_position_m"), kX0 + 0.2 * v + seedShift(seed), 1e-6) << r.at("run");
    EXPECT_EQ(r.at("end_reason"), r.at("stopped") == "1" ? "stopped" : "passed") << r.at("run");
  }
  EXPECT_EQ(per_seed, (std::map<std::string, int>{{"1", 5}, {"2", 4}, {"3", 5}}));

  // critical_velocities.csv: a row per seed and criterion, the spread in each.
  const std::string crit = readTextFile(out + "/critical_velocities.csv");
  EXPECT_EQ(crit.substr(0, crit.find('\n')),
            "scenario,angle_deg,berm,height_m,top_width_m,criterion,line_x_m,critical_kmh,kind,lo_kmh,hi_kmh,"
            "max_modelled_kmh,runs,resolution,particles,seed,seeds,seeds_interpolated,mean_kmh,min_kmh,max_kmh,mean_kind");
  expectSeedCriticalCsv(out + "/critical_velocities.csv");
  // In memory, the same (to result.json's digits).
  ASSERT_EQ(o.critical.size(), 6u);
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(o.critical[i].config.seed, kSeedExpect[i].seed);
    EXPECT_NEAR(o.critical[i].cv.kmh, kSeedExpect[i].kmh, 1e-4);
  }
  EXPECT_EQ(o.critical[1].cv.lo_kmh, 25.0);
  EXPECT_EQ(o.critical[3].cv.lo_kmh, 20.0);
  EXPECT_EQ(o.critical[5].spread.above, 1u);
  EXPECT_EQ(readTextFile(out + "/sweep.json"),
            "{\"resolution\": \"coarse\", \"seeds\": [1, 2, 3], \"unnamed_seed\": 1, \"max_time_s\": 20, \"length_m\": 0, "
            "\"active_set\": 1e-04, \"iterations\": 50}");

  // A seed given twice is refused.
  SweepSpec twice = seedSweep(out);
  twice.seeds = {1, 2, 1};
  EXPECT_THROW(runSweep(twice, fake.backend()), std::invalid_argument);
  std::system(("rm -rf '" + out + "'").c_str());
}

TEST(SweepSeeds, AResumeWithMoreSeedsRunsOnlyTheNewOnes) {
  const std::string out = tempDir();
  // A sweep of the default seed: names and sweep.json as before seeds.
  SweepSpec one = seedSweep(out);
  one.seeds = {1};
  FakeBackend fake;
  const SweepOutcome first = runSweep(one, fake.backend());
  EXPECT_EQ(fake.runs.load(), 5);
  EXPECT_TRUE(fileExists(out + "/runs/S2_tri_H2_10kmh/result.json"));
  ASSERT_EQ(first.critical.size(), 2u);
  EXPECT_EQ(first.critical[0].spread.seeds, 1u);
  EXPECT_EQ(first.critical[0].spread.mean_kmh, first.critical[0].cv.kmh);
  EXPECT_EQ(first.critical[0].spread.min_kmh, first.critical[0].cv.kmh);

  // Resumed with seeds 1, 2, 3: seed 1 is read back, seeds 2 and 3 run.
  FakeBackend more;
  const SweepOutcome o = runSweep(seedSweep(out), more.backend());
  EXPECT_EQ(more.runs.load(), 4 + 5);
  EXPECT_EQ(more.berms.load(), 2);
  EXPECT_EQ(o.status.resumed, 5u);
  expectSeedCriticalCsv(out + "/critical_velocities.csv");
  EXPECT_NE(readTextFile(out + "/sweep.json").find("\"seeds\": [1, 2, 3]"), std::string::npos);

  // Seed 2 alone: nothing runs; the tables hold that seed's runs.
  SweepSpec two = seedSweep(out);
  two.seeds = {2};
  FakeBackend again;
  const SweepOutcome o2 = runSweep(two, again.backend());
  EXPECT_EQ(again.runs.load(), 0);
  EXPECT_EQ(o2.status.resumed, 4u);
  const auto rows = readCsv(out + "/results.csv");
  ASSERT_EQ(rows.size(), 4u);
  for (const auto& r : rows) EXPECT_EQ(r.at("seed"), "2");
  EXPECT_NE(readTextFile(out + "/sweep.json").find("\"seeds\": [1, 2, 3]"), std::string::npos);
  std::system(("rm -rf '" + out + "'").c_str());
}

TEST(SweepSeeds, AFolderMadeBeforeSeedsKeepsItsNamesAndItsSeed) {
  const std::string out = tempDir();
  // A folder as a sweep with --seed 7 left it before seeds existed: its
  // berm and run files without the seed, sweep.json with "seed".
  SweepSpec s = seedSweep(out);
  s.seeds = {7};
  s.active_threshold = 0.0;  // as every run then was: full sweeps (a sweep.json without "active_set")
  s.iterations = 100;        // and up to 100 of them (without "iterations")
  FakeBackend fake;
  runSweep(s, fake.backend());
  ASSERT_EQ(fake.runs.load(), 4);  // x = -2.3 + 0.2 v passes C2 at 25 km/h
  ASSERT_EQ(std::rename((out + "/berms/tri_H2_L30_s7.berm").c_str(), (out + "/berms/tri_H2_L30.berm").c_str()), 0);
  for (double v : {10, 15, 20, 25})
    ASSERT_EQ(std::rename((out + "/runs/" + runName(7, v)).c_str(), (out + "/runs/" + runName(7, v, 7)).c_str()), 0);
  writeFileAtomically(out + "/sweep.json",
                      "{\"resolution\": \"coarse\", \"seed\": 7, \"max_time_s\": 20, \"length_m\": 0}\n");
  EXPECT_EQ(readSweepFolder(out).unnamed_seed, 7u);
  EXPECT_EQ(readSweepFolder(out).seeds, (std::vector<std::uint64_t>{7}));
  EXPECT_EQ(readSweepFolder(out).active_threshold, 0.0);
  EXPECT_EQ(readSweepFolder(out).iterations, 100);
  {
    // This build's default does not resume it: its runs had full sweeps.
    SweepSpec now = s;
    now.active_threshold = runDefault(RunParam::active_set);
    FakeBackend refused;
    EXPECT_THROW(runSweep(now, refused.backend()), AssetError);
    EXPECT_EQ(refused.runs.load(), 0);
  }
  {
    // Nor with full sweeps but this build's sweep cap.
    SweepSpec capped = s;
    capped.iterations = static_cast<int>(runDefault(RunParam::iterations));
    FakeBackend refused;
    EXPECT_THROW(runSweep(capped, refused.backend()), AssetError);
    EXPECT_EQ(refused.runs.load(), 0);
  }

  // The old command resumes it: nothing runs, the runs are seed 7's.
  FakeBackend resumed;
  const SweepOutcome o = runSweep(s, resumed.backend());
  EXPECT_EQ(resumed.runs.load(), 0);
  EXPECT_EQ(resumed.berms.load(), 0);
  EXPECT_EQ(o.status.resumed, 4u);
  for (const auto& r : readCsv(out + "/results.csv")) {
    EXPECT_EQ(r.at("seed"), "7");
    EXPECT_EQ(r.at("run"), runName(7, num(r, "speed_kmh"), 7));
  }
  // Adding seed 1: its files carry _s1, the old ones keep their names.
  SweepSpec both = s;
  both.seeds = {1, 7};
  FakeBackend added;
  const SweepOutcome o2 = runSweep(both, added.backend());
  EXPECT_EQ(added.runs.load(), 5);
  EXPECT_EQ(readTextFile(out + "/berms/tri_H2_L30_s1.berm"), "fake berm Tri");
  EXPECT_TRUE(fileExists(out + "/runs/S2_tri_H2_s1_30kmh/result.json"));
  EXPECT_EQ(readTextFile(out + "/sweep.json"),
            "{\"resolution\": \"coarse\", \"seeds\": [1, 7], \"unnamed_seed\": 7, \"max_time_s\": 20, \"length_m\": 0, "
            "\"active_set\": 0, \"iterations\": 100}");
  ASSERT_EQ(o2.critical.size(), 4u);
  // C1 at x = 0: seed 1 at 15 km/h, seed 7 at (3 - 0.7) / 0.2 = 11.5 km/h.
  EXPECT_NEAR(o2.critical[0].cv.kmh, 15.0, 1e-4);
  EXPECT_NEAR(o2.critical[2].cv.kmh, 11.5, 1e-4);
  EXPECT_NEAR(o2.critical[0].spread.mean_kmh, 13.25, 1e-4);
  // --collect reads the seeds from the names the same way.
  const SweepCollection c = collectSweep(out, [](const std::vector<std::string>&) {
    CommandResult r;
    r.status = 0;  // an empty queue
    return r;
  });
  ASSERT_EQ(c.runs.size(), 9u);
  EXPECT_EQ(c.runs.front().config.seed, 1u);
  EXPECT_EQ(c.runs.back().config.seed, 7u);
  EXPECT_EQ(c.critical.size(), 4u);
  EXPECT_NEAR(c.critical[2].cv.kmh, 11.5, 1e-4);
  std::system(("rm -rf '" + out + "'").c_str());
}

TEST(SweepSeeds, RunFolderNamesGiveTheirSeed) {
  SweepSpec s;
  s.out_dir = "unused";
  EXPECT_EQ(sweepRunSeed(s, "S2_tri_H2_30kmh"), 1u);
  EXPECT_EQ(sweepRunSeed(s, "S2_tri_H2_s12_30kmh"), 12u);
  EXPECT_EQ(sweepRunSeed(s, "S3_b10_tra1_H3_s0_12.5kmh"), 0u);
  s.unnamed_seed = 7;
  EXPECT_EQ(sweepRunSeed(s, "S3_b10_tra1_H3_12.5kmh"), 7u);
  EXPECT_EQ(sweepRunSeed(s, "S3_b10_tra1_H3_s1_12.5kmh"), 1u);
  s.seeds = {2, 7};
  const std::vector<SweepConfig> c = sweepConfigs(s);
  ASSERT_EQ(c.size(), 2u * 3 * (1 + 3 + 6 + 3));
  EXPECT_EQ(c[0].seed, 2u);
  EXPECT_EQ(c[1].seed, 7u);
  EXPECT_EQ(c[0].key(), c[1].key());
  EXPECT_EQ(sweepRunDir(s, c[0], 25), "runs/S1_tri_H2_s2_25kmh");
  EXPECT_EQ(sweepRunDir(s, c[1], 25), "runs/S1_tri_H2_25kmh");
  EXPECT_EQ(sweepBermFile(s, c[0]), "berms/tri_H2_L30_s2.berm");
  EXPECT_EQ(sweepRunSpec(s, c[0], 25).seed, 2u);
  EXPECT_EQ(parseSweepSeed("18446744073709551615"), 18446744073709551615ull);
  EXPECT_THROW(parseSweepSeed("18446744073709551616"), std::invalid_argument);
  EXPECT_THROW(parseSweepSeed("-1"), std::invalid_argument);
  EXPECT_THROW(parseSweepSeed("1.5"), std::invalid_argument);
}

}  // namespace
}  // namespace berm_sim
