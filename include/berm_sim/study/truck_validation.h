// Truck validations of model.md sections 3 and 4 (issue 3), run by the tests
// (reduced) and by `berm_sim validate truck-static | coast-down` (full).
#pragma once

#include <string>
#include <vector>

#include "berm_sim/study/truck_scene.h"

namespace berm_sim {

/// Static weight distribution on flat terrain (model.md Table 5).
struct AxleLoads {
  std::string state;          // load state
  double front_kN = 0.0;      // tyre-terrain normal force, front axle [kN]
  double rear_kN = 0.0;       // rear axle [kN]
  double total_kN = 0.0;
  double front_pct = 0.0;     // front share of the total [%]
  double weight_kN = 0.0;     // m g of the truck model [kN]
  double table_front_kN = 0.0, table_rear_kN = 0.0;  // Table 5
  double max_speed_m_s = 0.0;  // largest body speed at the end (at rest?)
};

struct TruckStaticOptions {
  std::string config_file;     // empty: the package's config/truck.yaml
  double settle_s = 6.0;       // simulated time before averaging [s] (suspension damping ratio ~0.06)
  double average_s = 2.0;      // averaging window [s]
  double h = 1e-3;
  int threads = 1;
};

/// Settles the truck in each load state ("empty", "loaded") and averages the
/// axle loads over the window.
std::vector<AxleLoads> runTruckStatic(const TruckStaticOptions& o,
                                      const std::vector<std::string>& states = {"empty", "loaded"});

/// Coast-down: the truck in neutral released at a speed on flat terrain.
struct CoastDownResult {
  std::string state;
  double release_speed_m_s = 0.0;  // set at release
  double initial_speed_m_s = 0.0;  // at the start of the fit window
  double final_speed_m_s = 0.0;
  double duration_s = 0.0;
  double deceleration_m_s2 = 0.0;       // least-squares slope of v(t), sign flipped
  double r2 = 0.0;                      // of the linear fit of v(t)
  double rolling_resistance_pct = 0.0;  // deceleration / g * 100 (effective resistance / weight)
  double distance_m = 0.0;
  double max_heading_change_deg = 0.0;
  std::vector<double> t, v;             // samples (every 0.1 s)
};

// The pass bands of these validations: pass_bands.h.

struct CoastDownOptions {
  std::string config_file;
  std::string state = "loaded";
  double speed_kmh = 50.0;
  double settle_s = 1.0;       // at rest on the terrain first: tyres and springs take the load
  double transient_s = 5.0;    // after release at speed, before the fit window
  double duration_s = 20.0;    // of the fit
  double h = 1e-3;
  int threads = 1;
};

CoastDownResult runCoastDown(const CoastDownOptions& o);

/// Least-squares line y = a + b x; returns b, sets the intercept and R^2.
double fitLine(const std::vector<double>& x, const std::vector<double>& y, double* intercept, double* r2);

// ------------------------------------------------------------------------
// Suspension drop test (issue 3: "a 0.2 m drop test; the chassis bounce
// frequency agrees with the suspension stiffness and sprung mass within
// 10 %").

struct BounceOptions {
  std::string config_file;     // empty: the package's config/truck.yaml
  std::string state = "loaded";
  double drop_height = 0.2;    // lift above the settled rest before release [m]
  double settle_s = 5.0;       // at rest on the terrain before the lift [s]
  double record_s = 6.0;       // recorded after the release [s]
  /// World::Settings::impact_velocity during the drop [m/s]; negative: the
  /// world's default (0.05 m/s). The impact stage leaves the springs and the
  /// tyre compliance out (they take no impulse), so the default threshold
  /// gives the physical landing through the springs.
  double impact_velocity = -1.0;
  double h = 1e-3;
  int threads = 1;
};

/// Analytic references and the measured bounce. The sprung body is chassis +
/// dump body (locked together); kingpins, rear bogie, hubs and tyres are on
/// the wheel side of the struts. Per front corner the strut is in series with
/// one tyre's radial stiffness, per rear side with two tyres (the bogie):
/// k_f = k_sf k_t / (k_sf + k_t), k_r = k_sr 2 k_t / (k_sr + 2 k_t).
/// The sprung centre of mass is not over the springs' elastic centre, so
/// heave couples with pitch: the physical reference is the heave-dominated
/// eigenfrequency of heave z (sprung COM) and pitch theta on the two spring
/// sets, K = [k_F + k_R, -(k_F a - k_R b); ., k_F a^2 + k_R b^2],
/// M = diag(m, I_yy) (k_F, k_R: axle totals; a, b: strut arms).
struct BounceResult {
  std::string state;
  // Model data (from the world bodies and joints after settling).
  double sprung_mass_kg = 0.0;
  double pitch_inertia_kgm2 = 0.0;   // sprung body about its COM, world y
  double front_arm_m = 0.0;          // front struts ahead of the sprung COM (a)
  double rear_arm_m = 0.0;           // rear struts behind it (b)
  double k_front_corner = 0.0, k_rear_side = 0.0, k_total = 0.0;  // [N/m]
  // Analytic frequencies [Hz].
  double f_heave_1dof_hz = 0.0;      // sqrt(K / m) / 2 pi, pitch ignored
  double f_pitch_1dof_hz = 0.0;      // sqrt((k_F a^2 + k_R b^2) / I) / 2 pi
  double f_mode_hz[2] = {0.0, 0.0};  // 2-DoF heave-pitch eigenfrequencies (ascending)
  double mode_heave_share[2] = {0.0, 0.0};  // share of each mode in the drop's heave response
  int heave_mode = 0;                // index of the heave-dominated mode (largest share)
  double f_heave_2dof_hz = 0.0;      // f_mode_hz[heave_mode]: the reference
  double f_heave_4dof_hz = 0.0;      // 2-DoF plus the front/rear unsprung masses between strut and tyre
  double f_heave_4dof_damped_hz = 0.0;  // the same with the strut and tyre dampers (damped frequency)
  double damping_ratio_estimate = 0.0;  // of that damped heave mode
  // Measured.
  double rest_height_m = 0.0;        // sprung COM height at rest before the lift
  double final_height_m = 0.0;       // mean over the last 0.5 s
  double airborne_until_s = 0.0;     // last time a tyre had no ground force (the linear window starts there)
  double f_measured_hz = 0.0;        // zero crossings of the sprung COM height (linear window)
  double f_measured_chassis_hz = 0.0;  // zero crossings of the chassis COM height
  double f_measured_modal_hz[2] = {0.0, 0.0};  // zero crossings of the 2-DoF modal coordinates
  int crossings = 0;                 // zero crossings used for f_measured_hz
  double damping_ratio_measured = 0.0;  // log decrement of the sprung COM height peaks (two modes: approximate)
  double max_drop_m = 0.0;           // largest sprung COM excursion below rest
  double max_rebound_m = 0.0;        // largest excursion above rest once all tyres have touched
  double first_contact_s = 0.0;      // first step with a tyre ground force or an impact
  double landing_speed_before_m_s = 0.0;  // sprung COM vertical speed the step before it
  double landing_speed_after_m_s = 0.0;   // and 10 ms after
  std::vector<double> t, z, pitch;   // samples every step: time, sprung COM height - rest, pitch - rest [rad]
};

/// Settles the truck, lifts it rigidly by drop_height (velocities zero),
/// releases it and measures the heave bounce against the analytic references.
BounceResult runBounceTest(const BounceOptions& o);

// ------------------------------------------------------------------------
// Straight-line stability (issue 3: "at 60 km/h the truck holds its heading
// within 0.5 deg over 100 m and no joint error grows").

/// Violation of the ideal (non-compliant, holonomic) rows of one joint:
/// Lock: anchor distance and relative rotation angle; Hinge: anchor distance
/// and angle between the two frames' z (axle) axes; Prismatic: anchor offset
/// perpendicular to the slide axis and relative rotation angle. Other types
/// (compliant lock, spring, velocity couplings) have no ideal position rows:
/// applicable = false.
struct JointViolation {
  bool applicable = false;
  double position_m = 0.0;
  double angle_rad = 0.0;
};
JointViolation jointViolation(const World& w, const Joint& j);

struct StraightLineOptions {
  std::string config_file;
  std::string state = "loaded";
  double speed_kmh = 60.0;
  double distance_m = 100.0;   // run until the chassis has travelled this far
  double settle_s = 1.0;       // at rest first
  double window_s = 1.0;       // joint errors: first and last window of the run
  double max_time_s = 30.0;    // give up (result.distance_m < distance_m)
  double h = 1e-3;
  int threads = 1;
};

struct StraightLineResult {
  std::string state;
  double initial_speed_m_s = 0.0, final_speed_m_s = 0.0;
  std::vector<double> t, v;            // forward speed samples (every 0.1 s)
  /// Largest slip speed of a tyre's lowest point right after
  /// Truck::setSpeed (rolling without slip: 0) [m/s].
  double release_tyre_slip_m_s = 0.0;
  double distance_m = 0.0;             // along the initial heading
  double duration_s = 0.0;
  double max_heading_change_deg = 0.0; // yaw of the chassis x axis
  double max_lateral_drift_m = 0.0;    // chassis COM across the initial heading
  double max_roll_deg = 0.0;           // chassis roll change from release
  // Max over the truck's joints of the ideal-row violations (jointViolation),
  // in the first and in the last window of the run.
  double joint_pos_first_m = 0.0, joint_pos_last_m = 0.0;
  double joint_ang_first_rad = 0.0, joint_ang_last_rad = 0.0;
  std::string worst_pos_joint_first, worst_pos_joint_last;  // where the max is
  std::string worst_ang_joint_first, worst_ang_joint_last;
  // Engaged velocity couplings (Pfaffian rows): max |sum c_i w_i . a_i| [rad/s].
  double coupling_first_rad_s = 0.0, coupling_last_rad_s = 0.0;
  struct PerJoint {
    std::string name;
    double pos_first_m = 0.0, pos_last_m = 0.0, ang_first_rad = 0.0, ang_last_rad = 0.0;
  };
  std::vector<PerJoint> joints;        // every joint with ideal position rows
};

StraightLineResult runStraightLine(const StraightLineOptions& o);

}  // namespace berm_sim
