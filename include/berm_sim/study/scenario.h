// One truck-berm run: scenarios S1-S4 of model.md section 6 (Table 9) and the
// back analysis of section 3.
//
// Frame: the berm frame of berm.h (berm along y on 0 ... L, cross section in
// x-z centred on x = 0, terrain z = 0); the truck comes from x < 0.
//
// Initial state (runScenario):
//   1. The loaded (or empty) truck settles alone on flat terrain for
//      presettle_s (tyres deflected, suspension compressed), at rest.
//   2. The berm: loaded from a berm file or generated (berm.h) at the
//      resolution's PSD; its smooth end walls stay for the particles only
//      (the truck does not see them).
//   3. The settled truck is placed with its heading from the approach angle
//      beta (between the berm axis and the direction of travel):
//        S1 reversing:  travel (sin b, cos b, 0), b = 90, heading -travel;
//        S2 head-on:    heading = travel, b = 90;
//        S3 shallow:    heading = travel, b = 10 or 30;
//        S4 skidding:   heading +y (body parallel to the berm, b = 0), the
//                       truck slides with velocity v (s, sqrt(1 - s^2), 0),
//                       s the skid ratio: the component toward the berm is
//                       s v; the wheels roll at the forward component.
//      Its leading point (the largest x of its collision geometry below the
//      berm's height: a dump body's tail above the crest does not count) is
//      clearance_m before the near toe; for b < 90 it is shifted along y so
//      that it reaches the berm's centreline near mid-length.
//   4. All bodies get the approach velocity, the wheels the matching rolling
//      speed; the drivetrain is in neutral (free rolling).
// Run: steps until the chassis has approached the berm (its velocity along
// +x) slower than stop_speed_m_s for stop_hold_s (stopped: at rest, or
// pushed back, since tyre and rock contacts are elastic and a slow truck
// bounces back), or all tyres are 2.5 m past the far toe (passed), or
// max_time_s. Every output_dt_s the six tyre centres
// (position, velocity, berm contact) and the chassis pose are recorded.
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "berm_sim/assets/robot_model.h"
#include "berm_sim/study/berm.h"
#include "berm_sim/study/criteria.h"
#include "berm_sim/study/run_parameters.h"
#include "berm_sim/study/scenario_table.h"

namespace berm_sim {

/// The defaults of the run parameters are the table's (run_parameters.h);
/// unset is std::nullopt.
struct ScenarioSpec {
  Scenario scenario = Scenario::S2;
  BermGeometry berm;              // type, H, B, L (batter 40 deg)
  double speed_kmh = runDefault(RunParam::speed_kmh);  // approach (travel) speed
  std::optional<double> angle_deg;  // beta; unset: the scenario's default_angle_deg
  double skid_ratio = runDefault(RunParam::skid_ratio);  // S4
  std::string load_state = runDefaultText(RunParam::load);
  std::string resolution = runDefaultText(RunParam::resolution);  // recorded; the PSD below is what is used
  Psd psd;                        // berm PSD (already scaled) when generating
  double psd_scale = 1.0;         // recorded
  std::string berm_file;          // a saved berm to load instead of generating
  std::string save_berm_file;     // when generating: save the berm here (berm file)
  std::string materials_file;     // empty: config/materials.yaml
  std::string truck_config;       // empty: config/truck.yaml
  std::optional<double> c1_override;  // unset: the geometry's C1 line (criteriaLines)
  double clearance_m = runDefault(RunParam::clearance);
  double presettle_s = 2.0;
  double max_time_s = runDefault(RunParam::max_time);
  double stop_speed_m_s = 0.1;
  double stop_hold_s = 0.5;
  double output_dt_s = 0.01;
  /// Particle sleeping (World::Settings::sleep_speed [m/s]) outside the
  /// truck's bounds grown by wake_margin_m on every side; 0: off.
  double sleep_speed = runDefault(RunParam::sleep_speed);
  double wake_margin_m = runDefault(RunParam::wake_margin);
  /// World::Settings::impact_holds_compliant: the tyre locks and struts
  /// held at velocity level in the impact stage (true) or left out (false).
  bool impact_holds_compliant = false;
  /// World::Settings::impact_velocity [m/s] and impact_substages; negative:
  /// World's defaults (0.05 m/s, 16). For ablations (docs/fidelity.md).
  double impact_velocity = -1.0;
  int impact_substages = -1;
  /// World::Settings::impact_onset_only: only contacts that were not
  /// pushing in the previous step can be impacts.
  bool impact_onset_only = true;
  double h = runDefault(RunParam::h);
  int iterations = static_cast<int>(runDefault(RunParam::iterations));
  double tolerance = 1e-4;
  /// World::Settings::active_threshold [m/s] (0: every contact every sweep).
  double active_threshold = runDefault(RunParam::active_set);
  std::uint64_t seed = static_cast<std::uint64_t>(runDefault(RunParam::seed));
  int threads = static_cast<int>(runDefault(RunParam::threads));
  bool adaptive_threads = true;  // World::Settings::adaptive_threads
  /// Called every output sample: simulated time [s], chassis speed [m/s],
  /// largest wheel x [m].
  std::function<void(double t, double speed, double max_wheel_x)> progress;
  /// Called while the berm is generated (BermSpec::progress), if it is.
  std::function<void(const FillProgress&)> berm_progress;
};

/// One output sample of the chassis.
struct ChassisSample {
  double t = 0.0;
  Pose pose;       // chassis centre of mass, berm frame
  Vec3 v = Vec3::Zero();
};

/// The truck's extent along the berm (y, [m]) beyond which a run ends as
/// "berm_end" (ScenarioResult::end_reason): 1 m beyond the berm's ends (0,
/// length), or beyond the truck's start where it starts beyond one (a berm
/// shorter than the truck is wide: tests, demos).
struct BermEndLimits {
  double y_lo = 0.0, y_hi = 0.0;
};
BermEndLimits bermEndLimits(double start_lo_y, double start_hi_y, double length_m);
/// The truck's bounds [lo_y, hi_y] reach beyond the limits.
bool beyondBermEnd(const BermEndLimits& l, double lo_y, double hi_y);

struct ScenarioResult {
  Scenario scenario = Scenario::S2;
  std::string berm;               // geometry type
  double height_m = 0.0, top_width_m = 0.0, length_m = 0.0, base_width_m = 0.0;
  double speed_kmh = 0.0, angle_deg = 0.0, skid_ratio = 0.0;
  std::string resolution;
  double psd_scale = 1.0;
  std::size_t particles = 0;
  double h_s = 0.0;               // time step [s]
  int iterations = 0;             // most PGS sweeps per step
  double active_threshold = 0.0;  // ScenarioSpec::active_threshold [m/s]
  std::string impact_joints;      // "free" or "held" (ScenarioSpec::impact_holds_compliant)
  std::string impacts;            // "onset" or "all" (ScenarioSpec::impact_onset_only)
  CriteriaLines lines;
  CriteriaResult criteria;
  bool stopped = false;           // arrested: no longer approaching the berm
  /// "stopped", "passed", "time_limit", or "berm_end": the truck rode along
  /// the berm beyond one of its ends (the run says nothing about the berm
  /// after that; a longer berm is needed).
  std::string end_reason;
  double stop_time_s = 0.0;       // simulated time at the end [s]
  double stopping_distance_m = 0.0;  // chassis travel from release to the end [m]
  double first_contact_t = -1.0;  // first tyre-berm contact [s] (-1: none)
  Pose final_pose;
  double max_penetration_m = 0.0;
  std::uint64_t steps = 0;
  double wall_s = 0.0;
  /// Wall time of the run's steps by stage, summed over the run (after the
  /// truck's presettle and the berm's generation), and the scenario's own
  /// per-step work (contact scan, output samples) [s].
  StageTimes stages;
  double wall_output_s = 0.0;
  double wall_setup_s = 0.0;      // truck presettle, berm generation or loading, placement [s]
  /// The world's heap by part (World::memoryUse) at the step where its
  /// total was largest.
  MemoryUse memory_peak;
  /// Threads the run's steps ran on (StepStats::threads, the thread
  /// governor's choice), mean over the steps; the most allowed is the spec's.
  double mean_threads = 0.0;
  int max_threads = 1;
  double mean_sweeps = 0.0;       // PGS sweeps per step, mean over the run
  /// Active-set sweeps (--active-set): the share of the batch updates of the
  /// main stage's sweeps that were made (1: every batch every sweep).
  double active_batch_share = 1.0;
  double max_residual_impact = 0.0;  // largest main-stage residual while a tyre touches the berm [m/s]
  std::vector<WheelTrack> wheels;
  std::vector<ChassisSample> chassis;
};

/// The berm of the full-scale test (model.md section 3): trapezium, height
/// 1.8 m, top width 3.2 m, base width 9.5 m (batter atan(1.8 / 3.15) = 29.7
/// deg), length 30 m; type "BackAnalysis".
BermGeometry backAnalysisBerm();

/// Figures per truck side ("left": tyres whose link name contains "left").
struct SideFigures {
  double climb_m = 0.0;  // largest wheel-centre rise past first contact [m]
  double disp_m = 0.0;   // largest horizontal displacement past first contact [m]
};
/// The left and right figures of a result (largest over each side's tyres).
void sideFigures(const ScenarioResult& r, SideFigures& left, SideFigures& right);

/// The back analysis' pass band per side: pass_bands.h (passes(SideFigures)).

/// The PSD scale of the coarse resolution preset: particles 2x the study's
/// size, 1/8 of the count.
constexpr double kCoarsePsdScale = 2.0;

/// The resolution presets (`--resolution`): the study's PSD scaled by
/// psd_scale. docs/fidelity.md gives each one's measured deviation from
/// full on the back analysis and on S1.
struct ResolutionPreset {
  const char* name;
  double psd_scale;
  const char* doc;
};
inline constexpr ResolutionPreset kResolutionPresets[] = {
    {"coarse", kCoarsePsdScale, "PSD x 2: 1/8 of the particles, quick; the berm is stronger than at full"},
    {"medium", 1.4, "PSD x 1.4: about 1/3 of the particles"},
    {"full", 1.0, "the study's PSD"},
};
/// The preset's PSD scale; throws std::invalid_argument naming the presets.
double resolutionPsdScale(const std::string& name);
/// "coarse, medium or full", for messages.
std::string resolutionNames();

/// The resolution label of a PSD scale: a preset's name, "custom" for any
/// other. A run on a berm file reports its file's
/// (ScenarioResult::resolution), whatever the spec says.
std::string resolutionLabel(double psd_scale);

/// The spec of a study run (`berm_sim run`, `berm_sim sweep`): berm "tri",
/// "tra1" or "tra2" (Table 8: top width 0, 1, 2 m, batter 40 deg), length
/// length_m or, unset, the scenario's default_length_m (30 m
/// for S1/S2, 60 m for S3/S4);
/// resolution a preset of kResolutionPresets (the study's PSD,
/// config/psd/waste_rock.yaml, scaled by its psd_scale). The other fields keep
/// their defaults. Throws std::invalid_argument for an unknown berm or
/// resolution, AssetError if the PSD file is bad.
ScenarioSpec studyScenarioSpec(Scenario scenario, const std::string& berm, double height_m,
                               double speed_kmh, const std::string& resolution,
                               std::optional<double> length_m = std::nullopt);

/// Generates the spec's berm (mould fill and relaxation, berm.h, at the spec's
/// PSD, seed and threads) and saves it as a berm file, atomically; a run with
/// berm_file set to it starts from exactly these particles. Returns the
/// particle count. Throws like runScenario.
std::size_t generateScenarioBerm(const ScenarioSpec& spec, const std::string& file);

/// The particle count of the spec's berm, estimated without generating it:
/// the solid volume generateBerm samples (mould volume x packing_guess,
/// berm.h) over the PSD's number-mean particle volume (numberMeanVolume,
/// psd_sampler.h), the count sampleDiametersForVolume expects. For bounds on
/// requests (the node's ~max_particles) before hours of generation. A double:
/// a silly spec may exceed any integer. Throws like validate(spec).
double estimatedBermParticles(const ScenarioSpec& spec);

/// The parameters generateScenarioBerm records in the berm file of `spec`
/// (geometry, PSD, seed and the generation's notes: h, iterations,
/// relaxation criterion), without generating anything.
BermParams scenarioBermParams(const ScenarioSpec& spec);

/// Throws an AssetError naming `file` and each differing parameter when the
/// berm file's header (readBermStateHeader) differs from what
/// generateScenarioBerm would write for `spec` now: e.g. a berm a sweep made
/// with an earlier version's relaxation criterion. Throws like
/// readBermStateHeader for a file that is not a berm file.
void checkScenarioBerm(const ScenarioSpec& spec, const std::string& file);

class World;
class Truck;

/// One scenario run, stepped by the caller (the ROS node, the renderer);
/// runScenario() is `ScenarioRun r(spec); while (r.step()) {} r.finish()`.
/// The constructor does steps 1-4 above (presettle, berm, placement,
/// velocities) and records the first output sample.
class ScenarioRun {
 public:
  /// Throws like runScenario.
  explicit ScenarioRun(const ScenarioSpec& spec);
  ~ScenarioRun();
  ScenarioRun(const ScenarioRun&) = delete;
  ScenarioRun& operator=(const ScenarioRun&) = delete;

  /// Advances one time step and checks the end conditions; false once the
  /// run has ended (stopped, passed or the time limit), with no step taken
  /// after that. Throws NumericalBlowUp.
  bool step();
  bool ended() const;
  /// Simulated time since the release [s].
  double time() const;
  /// The result (criteria, final pose, wall time) of the run so far; the
  /// run counts as ended afterwards.
  ScenarioResult finish();
  /// The result being recorded: lines, wheel tracks and chassis samples so
  /// far (criteria are filled in by finish()).
  const ScenarioResult& partial() const;

  const ScenarioSpec& spec() const;
  const World& world() const;
  World& world();
  const Truck& truck() const;
  Truck& truck();
  /// The truck's URDF (links in the order of truck().links(), joints).
  const RobotModel& model() const;
  /// Tyre bodies, in the order of the result's wheels (front, then rear).
  const std::vector<std::uint32_t>& tyres() const;
  /// Per tyre: in contact with a particle in the last step.
  const std::vector<bool>& tyreContacts() const;
  /// The berm's geometry (from the berm file when one was loaded).
  const BermGeometry& geometry() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> d_;
};

/// Runs one scenario. Throws std::invalid_argument for a bad spec,
/// AssetError for bad files, NumericalBlowUp on a blow-up.
ScenarioResult runScenario(const ScenarioSpec& spec);

/// The result as one JSON object (one line), with the keys of issue #5.
std::string scenarioJson(const ScenarioResult& r);

/// Writes the time series as CSV (t, then per wheel x, y, z, vx, vy, vz,
/// contact, then the chassis x, y, z, yaw, speed), atomically.
void writeScenarioCsv(const std::string& file, const ScenarioResult& r);

/// Creates `dir` and writes timeseries.csv and then result.json (the JSON of
/// scenarioJson) into it, each atomically: a result.json that exists belongs
/// to a finished run. Throws AssetError.
void writeScenarioOutputs(const std::string& dir, const ScenarioResult& r);

}  // namespace berm_sim
