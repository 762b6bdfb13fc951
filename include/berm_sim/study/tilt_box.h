// The tilt-box calibration test (model.md section 3).
//
// Rig: two stacked square compartments, inside 0.72 m x 0.72 m, each 0.2 m
// high, walls 0.035 m thick. The lower compartment (floor and four walls) is
// a kinematic body; the upper one is a frame of four walls without a floor,
// standing on the lower walls. The upper frame is held by frictionless guides
// (the core has no box-box contact, and guides keep the failure in the
// material, not at the frames' rims): it slides along the tilt direction and
// may rise off its seat, as the shear zone dilates, but neither sinks below
// it nor turns. It moves only when the rock in it shears off the rock below
// the interface.
//
// Procedure (runTiltBox):
//   1. Fill. Diameters from the PSD (normally the study's curve x 0.1) for
//      the rig's inside volume (0.72 x 0.72 x 0.4 m) times packing_guess,
//      inserted and settled in a box of planes with the rig's rough surface
//      material (fillMould), trimmed at the top of the upper compartment.
//   2. Rest. The particles move to the rig (boxes instead of planes) and
//      settle at 0 deg.
//   3. Tilt. The lower compartment turns at a constant rate about the y axis
//      through the centre of the interface (x goes downhill); the upper
//      frame follows through the guide and the rock. Every step the frame's
//      slide along the guide, relative to the lower compartment, is read.
//      The tilt angle is the angle at which the upper compartment slides
//      off: by default (slip_window_s 0) the first step at which its total
//      slide since the tilt's start has passed slide_threshold_m (10 mm,
//      1.4 % of the 0.72 m compartment); with a slip window, the first step
//      at which it has slid slide_threshold_m within the last slip_window_s
//      (counted from the tilt's start before that). onset_deg is the angle
//      at which the total slide first exceeds onset_threshold_m, slide_deg
//      where it first exceeds slide_threshold_m. The run stops at the slide
//      off or at max_tilt_deg.
//
//      Why the total slide: below the failure the sample creeps (PGS,
//      capped at `iterations` sweeps a step, leaves the friction rows short
//      of convergence, so the sample yields a little under a steady
//      tangential load, and grains rearrange in small slips), and the full
//      rig did not slip abruptly. Tilted from 0 deg at 2 deg/s
//      (2026-12-18) the frame crept 0.95 mm by 10 deg, 5.7 mm by 30, 9.6 mm
//      by 40, then sped up to about 2 mm per degree by 45 deg: a slip of
//      10 mm within 0.5 s (1 deg) had not come by 45 deg. The sample
//      yields gradually, so the angle is read at a displacement, as the
//      peak of a shear test is read at a strain. What that costs: the
//      creep before the failure counts, so the angle depends on the start
//      angle and the tilt rate (full rig: 42.5 deg from 30 deg, 40-41 deg
//      from 0 deg). A slide speed alone (10 mm/s over 0.05 s, tried) fires
//      at the first small slips, 1-3 deg after the 1 mm onset on the CI
//      rig. The windowed criterion stays for rigs that do slip.
//
// Materials: rock-rock from the materials config with mu_s and mu_r
// overridden; the box surfaces use the config's "terrain" pair with rock
// (rough: friction 1.0, rolling 0.5), so the failure runs through the rock.
// The frame's mass is that of plywood walls (frame_density, 600 kg/m^3:
// 12.8 kg against ~160 kg of rock in it) and counts in the driving force.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "berm_sim/assets/materials_config.h"
#include "berm_sim/assets/psd.h"
#include "berm_sim/core/world.h"
#include "berm_sim/study/mould_fill.h"

namespace berm_sim {

struct TiltBoxSpec {
  Psd psd;                       // as used (already scaled)
  double psd_scale = 0.1;        // recorded only
  MaterialsConfig materials;     // must name "rock" and "terrain"
  double mu_s = 0.5;             // rock-rock surface friction
  double mu_r = 0.2;             // rock-rock rolling resistance
  std::uint64_t seed = 1;
  double inside = 0.72;          // inside width of both compartments [m]
  double compartment_height = 0.2;  // [m]
  double wall = 0.035;           // wall thickness [m]
  double frame_density = 600.0;  // upper frame walls [kg/m^3]
  double packing_guess = 0.6;
  double tilt_rate_deg_s = 2.0;  // constant tilt rate [deg/s]
  double start_deg = 0.0;        // the rig is set to this angle before the rest phase
  double max_tilt_deg = 70.0;    // give up here
  double slide_threshold_m = 0.01;   // slid off: this far in all, or within slip_window_s [m]
  double slip_window_s = 0.0;        // 0: the total slide; else from h to 10 [s]
  double onset_threshold_m = 0.001;  // onset_deg: the total slide passes this [m]
  double h = 2e-3;               // time step [s]
  int iterations = 50;           // PGS sweeps, at most (the cap is reached while tilting)
  double tolerance = 1e-4;       // PGS tolerance [m/s]
  /// World::Settings::impact_onset_only: the rock's contacts with the upper
  /// frame (a dynamic body) are impacts only at their onset (the default
  /// since 2026-12-25); false: at any approach (the rule before).
  bool impact_onset_only = true;
  double rest_min_s = 0.5, rest_max_s = 2.0;  // the rest: at least min, then until settled, at most max
  int threads = 1;
  /// Called once at the start of the fill and rest phases (slide_m 0), then
  /// about every `progress_interval_s` of simulated rest and tilt: phase
  /// ("fill", "rest", "tilt"), tilt angle [deg], slide [m] (for "rest": the
  /// time at rest so far [s]), the last step's statistics.
  std::function<void(const char* phase, double angle_deg, double slide_m, const StepStats& last)> progress;
  double progress_interval_s = 0.5;
  /// The fill's own reports (MouldSpec::progress: rounds, insertions,
  /// settling); changes nothing.
  std::function<void(const FillProgress&)> fill_progress;
};

struct TiltBoxResult {
  bool slid = false;             // the upper compartment slid off
  double tilt_deg = 0.0;         // angle at the slip (max_tilt_deg if !slid)
  double onset_deg = 0.0;        // angle at onset_threshold_m (0 if never)
  double slide_deg = 0.0;        // angle where the total slide passed slide_threshold_m (0 if never)
  double creep_m = 0.0;          // the total slide a window before the slip: creep [m] (0 if !slid or no window)
  std::size_t particles = 0;
  std::size_t particles_upper = 0;   // centre above the interface after the rest phase
  std::size_t unplaced = 0;
  double packing_fraction = 0.0; // solid volume / inside volume (0.72^2 x 0.4)
  double rock_mass_kg = 0.0;
  double frame_mass_kg = 0.0;
  double d_min_m = 0.0, d_max_m = 0.0;
  double max_lift_m = 0.0;       // highest rise of the frame off its seat (dilation) [m]
  double fill_s = 0.0, rest_s = 0.0, tilt_s = 0.0;  // simulated time per phase [s]
  std::uint64_t steps = 0;
  double mean_iterations = 0.0;  // PGS sweeps per step during the tilt
  double wall_s = 0.0;
};

/// Runs the tilt-box test. Throws std::invalid_argument on a bad spec and
/// NumericalBlowUp when the simulation blows up.
TiltBoxResult runTiltBox(const TiltBoxSpec& spec);

}  // namespace berm_sim
