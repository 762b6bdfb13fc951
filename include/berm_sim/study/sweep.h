// A speed sweep of the study (model.md section 7): every configuration
// (scenario x approach angle x berm geometry x height) run at increasing
// approach speeds on each berm realisation (seed), in parallel on local
// cores, and the critical velocity of each configuration, seed and criterion
// from the stopping positions, with its mean, minimum and maximum over the
// seeds.
//
// Folder layout (SweepSpec::out_dir; docs/cli.md "berm_sim sweep"):
//   sweep.json                     the settings every run shares (resolution,
//                                  time limit, berm length; a resumed sweep
//                                  must ask for the same ones), the seeds
//                                  swept so far and the unnamed seed
//   berms/<berm>_H<h>_L<l>[_s<n>].berm
//                                  each berm realisation, generated once
//                                  (berm file) and reused by all scenarios
//                                  and speeds on it
//   runs/<config>[_s<n>]_<v>kmh/   one run: result.json and timeseries.csv
//                                  (berm_sim run's files), or error.txt for
//                                  a run that failed (numerical blow-up)
//   results.csv                    one row per finished run
//   critical_velocities.csv        one row per configuration, seed and
//                                  criterion, with the spread over the seeds
//   (<config> is e.g. S2_tri_H2, S3_b10_tra1_H3. _s<n> names the seed n, except
//   for the folder's unnamed seed (SweepSpec::unnamed_seed): 1, so a sweep of
//   seed 1 alone names its files as before seeds existed, and a folder made
//   before then with another seed keeps its names.)
//
// Resume: every file is written atomically (to a temporary name, then
// renamed), and a run whose result.json exists is read instead of run, so a
// killed sweep loses only the runs that were in flight.
//
// Speeds above the first speed at which a configuration passed its last line
// (C2; C1 in S1) on a seed are not run on that seed unless all_speeds: they
// cannot change its critical velocity, which counts the first crossing
// (critical_velocity.h).
//
// Reproducible: a run's result depends only on its spec (berm file, speed,
// seed, threads_per_run), not on the order or the number of jobs.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "berm_sim/study/critical_velocity.h"
#include "berm_sim/study/run_parameters.h"
#include "berm_sim/study/scenario.h"

namespace berm_sim {

/// One configuration: scenario, approach angle, berm geometry and height, on
/// one berm realisation (seed).
struct SweepConfig {
  Scenario scenario = Scenario::S2;  // one of the study's (ScenarioFacts::in_study)
  double angle_deg = 90;   // beta
  std::string berm;        // tri, tra1, tra2
  double height_m = runDefault(RunParam::height);
  /// The berm's sampling seed (ScenarioSpec::seed).
  std::uint64_t seed = static_cast<std::uint64_t>(runDefault(RunParam::seed));
  /// The configuration without the seed: "S2_tri_H2"; S3 adds the angle:
  /// "S3_b10_tra1_H3".
  std::string key() const;
};

/// What a sweep keeps of a finished run (its result.json).
struct SweepRunSummary {
  SweepConfig config;      // config.seed: from the run's folder name (result.json has no seed)
  std::string run;         // the run folder's name ("S2_tri_H2_s2_30kmh"); empty from runSummary
  double speed_kmh = 0.0;
  double top_width_m = 0.0;
  std::string resolution;
  std::size_t particles = 0;
  bool stopped = false;
  std::string end_reason;  // result.json's ("berm_end": the truck reached an end of the berm)
  bool passed_c1 = false;
  bool passed_c2 = false;
  bool c2_applies = true;
  double c1_x_m = 0.0, c2_x_m = 0.0;
  double max_wheel_pos_m = 0.0;  // the stopping position [m], berm frame
  double max_wheel_x_m = 0.0;    // past first contact [m]
  double max_climb_m = 0.0;
  double wall_s = 0.0;
};

/// The summary of a result (config.berm from the geometry type: "tri", ...).
SweepRunSummary runSummary(const ScenarioResult& r);
/// Reads a result.json written by writeScenarioOutputs; `run` is the name of
/// the folder holding it, config.seed stays 1 (the caller knows the seed:
/// sweepRunSeed). AssetError if it is not one.
SweepRunSummary readRunSummary(const std::string& result_json);

/// The options `berm_sim run` shares (resolution, length, seed, max_time,
/// threads) default to their rows of the run parameters' table
/// (run_parameters.h; test_run_parameters checks it).
struct SweepSpec {
  std::vector<Scenario> scenarios{Scenario::S1, Scenario::S2, Scenario::S3, Scenario::S4};
  /// Berm geometries; empty: Table 9's (S1 tri; S2-S4 tri, tra1, tra2).
  std::vector<std::string> berms;
  std::vector<double> heights{2.0, 3.0, 4.0};
  /// Approach speeds [km/h]; empty: Table 9's range (S1 5-30, S2-S4 10-70)
  /// in steps of speed_step_kmh.
  std::vector<double> speeds;
  double speed_step_kmh = 5.0;
  std::vector<double> s3_angles{10.0, 30.0};  // beta of S3 [deg]
  std::string resolution = runDefaultText(RunParam::resolution);
  double length_m = 0.0;  // berm length; <= 0: unset, the scenario's default_length_m (30 m S1/S2, 60 m S3/S4)
  /// The berm realisations: each configuration runs on the berm of each seed.
  std::vector<std::uint64_t> seeds{static_cast<std::uint64_t>(runDefault(RunParam::seed))};
  /// The seed whose berm and run files carry no "_s<n>" in their names: 1,
  /// or the seed a folder made before seeds existed was swept with (its
  /// sweep.json's "seed"). claimSweepFolder and readSweepFolder set it from
  /// the folder; runSweep and submitSlurmSweep use the folder's.
  std::uint64_t unnamed_seed = 1;
  double max_time_s = runDefault(RunParam::max_time);
  /// The runs' active-set sweeps (ScenarioSpec::active_threshold): the run
  /// default; recorded in sweep.json, where a folder from before has none
  /// (read as 0, full sweeps), so that a sweep does not mix the two.
  double active_threshold = runDefault(RunParam::active_set);
  /// The runs' most PGS sweeps per step (ScenarioSpec::iterations): the run
  /// default; recorded in sweep.json, where a folder from before has none
  /// (read as 100, the default then), so that a sweep does not mix the two.
  int iterations = static_cast<int>(runDefault(RunParam::iterations));
  int jobs = 1;             // runs at once
  int threads_per_run = static_cast<int>(runDefault(RunParam::threads));  // solver threads of each run
  bool all_speeds = false;  // run the speeds above a configuration's passing speed too
  bool retry_failed = false;  // run again the runs that failed before (error.txt)
  std::string out_dir;
  /// Called on each run's spec before it runs (tests: a shorter time limit).
  std::function<void(ScenarioSpec&)> adjust;
};

/// The configurations of a sweep on each seed, in order (scenario, angle,
/// berm, height, seed ascending). Throws std::invalid_argument for an unknown
/// scenario or berm, a height outside (0, 10] m, an angle outside [1, 90) deg
/// for S3, no seeds or a seed given twice.
std::vector<SweepConfig> sweepConfigs(const SweepSpec& spec);
/// The speeds of a scenario [km/h], ascending.
std::vector<double> sweepSpeeds(const SweepSpec& spec, Scenario scenario);
/// The spec of one run (its berm_file set to the configuration's berm).
ScenarioSpec sweepRunSpec(const SweepSpec& spec, const SweepConfig& c, double speed_kmh);
/// The berm file of a configuration, relative to out_dir
/// ("berms/tri_H2_L30.berm", "berms/tri_H2_L30_s2.berm").
std::string sweepBermFile(const SweepSpec& spec, const SweepConfig& c);
/// The run folder, relative to out_dir ("runs/S2_tri_H2_30kmh",
/// "runs/S2_tri_H2_s2_30kmh").
std::string sweepRunDir(const SweepSpec& spec, const SweepConfig& c, double speed_kmh);
/// A seed as written on the command line, in sweep.json or a task list: a
/// non-negative whole number below 2^64. std::invalid_argument otherwise.
std::uint64_t parseSweepSeed(const std::string& text);
/// The seed of a run folder's name (sweepRunDir without "runs/"): the n of
/// its "_s<n>_<v>kmh" ending, else spec.unnamed_seed.
std::uint64_t sweepRunSeed(const SweepSpec& spec, const std::string& run_name);

/// The critical velocity of one configuration on one seed for one criterion.
struct CriticalRow {
  SweepConfig config;  // with the seed
  double top_width_m = 0.0;
  std::string criterion;  // "C1", "C2"
  double line_x_m = 0.0;
  CriticalVelocity cv;
  double max_modelled_kmh = 0.0;  // the top of the configuration's speed range
  std::size_t runs = 0;           // finished runs used
  std::string resolution;
  std::size_t particles = 0;
  /// Over the configuration's seeds for this criterion (the same in each of
  /// its seeds' rows).
  SeedSpread spread;
};

/// Groups finished runs by configuration and seed and interpolates each
/// criterion (C2 not for S1); rows by configuration (first seen), seed
/// (ascending), criterion, each with the spread over the configuration's
/// seeds. max_modelled_kmh of a configuration: the largest of its runs'
/// speeds (over all seeds) and `max_speed_kmh(scenario)` when given.
std::vector<CriticalRow> criticalVelocities(const std::vector<SweepRunSummary>& runs,
                                            const std::function<double(Scenario)>& max_speed_kmh = {});

/// CSV texts (a header line, then one line per row).
std::string resultsCsv(const std::vector<SweepRunSummary>& runs);
std::string criticalVelocitiesCsv(const std::vector<CriticalRow>& rows);

/// What the sweep does: generate a berm file, check that a berm file already
/// in the folder is the one make_berm would make now (throws if not), run one
/// scenario. Tests put cheap stand-ins here.
struct SweepBackend {
  std::function<std::size_t(const ScenarioSpec&, const std::string& file)> make_berm = generateScenarioBerm;
  std::function<void(const ScenarioSpec&, const std::string& file)> check_berm = checkScenarioBerm;
  std::function<ScenarioResult(const ScenarioSpec&)> run = runScenario;
};

/// Generates the berm file of configuration `c` (out_dir/sweepBermFile) with
/// backend.make_berm and returns its particle count; throws what it throws.
/// `progress` becomes the scenario's berm_progress (reports of the fill and
/// relaxation).
std::size_t makeSweepBerm(const SweepSpec& spec, const SweepConfig& c, const SweepBackend& backend,
                          const std::function<void(const FillProgress&)>& progress = {});

/// Checks the berm file of configuration `c` that is already in the folder
/// with backend.check_berm (against the spec makeSweepBerm would generate it
/// from): a sweep resumed after an update that changed how berms are made
/// stops with the differences instead of mixing berms.
void checkSweepBerm(const SweepSpec& spec, const SweepConfig& c, const SweepBackend& backend);

/// What executeSweepRun did.
struct SweepRunOutcome {
  bool ok = false;
  SweepRunSummary summary;  // when ok
  std::string error;        // when not
  double wall_s = 0.0;
};

/// Runs one run of a sweep and writes its folder (sweepRunDir): result.json
/// and timeseries.csv, or error.txt with the message when it fails (a missing
/// berm file is such a failure). `on_time` gets the simulated time as it runs.
/// The same for a local sweep and for a Slurm array task (sweep_slurm.h).
SweepRunOutcome executeSweepRun(const SweepSpec& spec, const SweepConfig& c, double speed_kmh,
                                const SweepBackend& backend, const std::function<void(double)>& on_time = {});

/// Checks the spec and writes out_dir/sweep.json, or checks an existing one
/// against it (std::invalid_argument, AssetError as runSweep) and adds the
/// spec's seeds to the ones it lists. Returns the spec with the folder's
/// unnamed_seed.
SweepSpec claimSweepFolder(const SweepSpec& spec);
/// A spec with the shared settings of the sweep folder (its sweep.json):
/// resolution, seeds swept so far, unnamed_seed, max_time_s, length_m, active_set,
/// iterations;
/// out_dir set. AssetError if out_dir is not a sweep folder.
SweepSpec readSweepFolder(const std::string& out_dir);

/// The state of a sweep, for progress reports.
struct SweepStatus {
  std::size_t total = 0;      // runs of the sweep (before skipping)
  std::size_t done = 0;       // finished: run now or resumed
  std::size_t resumed = 0;    // of done: read from an earlier sweep
  std::size_t skipped = 0;    // above a passing speed
  std::size_t failed = 0;
  std::size_t berms_made = 0;
  double elapsed_s = 0.0;
  double eta_s = -1.0;        // -1: not known yet
  /// eta_s is a lower bound: a run in flight has taken longer than the mean.
  bool eta_lower_bound = false;
  std::string event;          // what just happened ("" for a periodic report)
  /// The runs in flight: "<run> t 3.2 s" (or "<berm>: generating").
  std::vector<std::string> running;
};

/// Estimated wall time left: the pending runs at the mean run time and each
/// run in flight for what the mean leaves of it (elapsed_s: wall time since
/// it started), spread over `jobs` workers. It cannot know which pending
/// runs a later passing speed will skip, and counts them all. `*lower_bound`
/// is set when a run in flight is past the mean: its remainder is unknown and
/// counted as 0.
double sweepEtaSeconds(double mean_run_s, std::size_t pending, const std::vector<double>& running_elapsed_s,
                       std::size_t jobs, bool* lower_bound);

struct SweepOutcome {
  std::vector<SweepRunSummary> runs;   // finished, by configuration and speed
  std::vector<CriticalRow> critical;
  SweepStatus status;
  std::vector<std::string> failures;   // "<run>: <message>"
};

/// Runs the sweep (see the top of this file). `progress` is called after
/// each event and every `progress_interval_s` in between, from the calling
/// thread. Throws std::invalid_argument for a bad spec, AssetError when
/// out_dir holds a sweep with other shared settings or cannot be written.
SweepOutcome runSweep(const SweepSpec& spec, const SweepBackend& backend = SweepBackend(),
                      const std::function<void(const SweepStatus&)>& progress = {},
                      double progress_interval_s = 30.0);

}  // namespace berm_sim
