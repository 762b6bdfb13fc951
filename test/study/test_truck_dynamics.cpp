// Truck dynamics (issue 3): the 0.2 m suspension drop test and the 60 km/h
// straight-line run. The tests print their measured figures.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "berm_sim/study/pass_bands.h"
#include "berm_sim/study/truck_validation.h"

namespace berm_sim {
namespace {

// Drop test: "the chassis bounce frequency agrees with the suspension
// stiffness and sprung mass within 10 %". Sprung body: chassis + loaded dump
// body (the rear bogie hangs below the rear struts with the wheels: unsprung).
// Springs: strut in series with the tyre radial stiffness (one tyre per front
// corner, two per rear side). The sprung centre of mass is not over the
// elastic centre, so heave couples with pitch; the physical reference is the
// heave-dominated eigenfrequency of the 2-DoF heave-pitch model (pitch
// inertia of the sprung body about its centre of mass), the mode a uniform
// drop excites most. The 1-DoF sqrt(K/m) is printed beside it. The drop
// runs with the world's default impact threshold: the impact stage leaves
// springs and tyre compliance out, so the springs take the landing.
TEST(TruckDynamics, DropTestBounceFrequencyMatchesSuspension) {
  BounceOptions o;
  const BounceResult r = runBounceTest(o);
  std::printf("drop test %s (%.2f m): sprung mass %.1f t, pitch inertia %.4g kg m^2, arms a %.3f m (front), "
              "b %.3f m (rear)\n",
              r.state.c_str(), o.drop_height, r.sprung_mass_kg / 1e3, r.pitch_inertia_kgm2, r.front_arm_m,
              r.rear_arm_m);
  std::printf("  springs: front corner %.4g N/m, rear side %.4g N/m, total K %.4g N/m; moment imbalance "
              "k_F a - k_R b = %.3g N\n",
              r.k_front_corner, r.k_rear_side, r.k_total,
              2 * r.k_front_corner * r.front_arm_m - 2 * r.k_rear_side * r.rear_arm_m);
  std::printf("  analytic: 1-DoF heave %.4f Hz, 1-DoF pitch %.4f Hz; 2-DoF modes %.4f Hz (heave share %.2f) and "
              "%.4f Hz (%.2f): reference %.4f Hz; 4-DoF (unsprung masses) heave %.4f Hz, damped %.4f Hz, damping "
              "ratio %.3f\n",
              r.f_heave_1dof_hz, r.f_pitch_1dof_hz, r.f_mode_hz[0], r.mode_heave_share[0], r.f_mode_hz[1],
              r.mode_heave_share[1], r.f_heave_2dof_hz, r.f_heave_4dof_hz, r.f_heave_4dof_damped_hz,
              r.damping_ratio_estimate);
  std::printf("  measured: sprung COM height %.4f Hz (%d crossings after %.3f s, last tyre lift-off), chassis COM "
              "%.4f Hz, modal coordinates %.4f / %.4f Hz; damping ratio %.3f; max drop %.3f m, max rebound %.3f m; "
              "rest %.4f m, final %.4f m\n",
              r.f_measured_hz, r.crossings, r.airborne_until_s, r.f_measured_chassis_hz, r.f_measured_modal_hz[0],
              r.f_measured_modal_hz[1], r.damping_ratio_measured, r.max_drop_m, r.max_rebound_m, r.rest_height_m,
              r.final_height_m);
  std::printf("  landing at %.3f s: sprung COM %.3f m/s before, %.3f m/s 10 ms after\n", r.first_contact_s,
              r.landing_speed_before_m_s, r.landing_speed_after_m_s);
  std::printf("  measured / 2-DoF heave %.4f, measured / 1-DoF %.4f, modal / 2-DoF modes %.4f %.4f\n",
              r.f_measured_hz / r.f_heave_2dof_hz, r.f_measured_hz / r.f_heave_1dof_hz,
              r.f_measured_modal_hz[0] / r.f_mode_hz[0], r.f_measured_modal_hz[1] / r.f_mode_hz[1]);

  EXPECT_NEAR(r.sprung_mass_kg, 592900.0, 1.0);  // 180 t + 52.9 t + 360 t
  EXPECT_GE(r.crossings, 6);
  EXPECT_NEAR(r.f_measured_hz / r.f_heave_2dof_hz, 1.0, pass_bands::kBounceFrequencyTolerance);
  EXPECT_TRUE(passes(r));
  EXPECT_NEAR(r.f_measured_chassis_hz / r.f_heave_2dof_hz, 1.0, 0.10);
  EXPECT_NEAR(r.f_measured_modal_hz[r.heave_mode] / r.f_heave_2dof_hz, 1.0, 0.10);
  const int pitch_mode = 1 - r.heave_mode;  // the other modal coordinate: the pitch inertia
  EXPECT_NEAR(r.f_measured_modal_hz[pitch_mode] / r.f_mode_hz[pitch_mode], 1.0, 0.10);
  EXPECT_NEAR(r.final_height_m, r.rest_height_m, 2e-3);  // back to its rest
  // The springs take the landing: the sprung body is still moving down
  // 10 ms after the first tyre contact, and it sinks below its rest by more
  // than its static deflection m g / K.
  EXPECT_LT(r.landing_speed_after_m_s, 0.5 * r.landing_speed_before_m_s);
  EXPECT_GT(r.max_drop_m, r.sprung_mass_kg * 9.81 / r.k_total);
}

// Straight line: "at 60 km/h the truck holds its heading within 0.5 deg over
// 100 m and no joint error grows". Joint errors: the violations of every
// ideal joint row (body lock, axle hinges, strut prismatics), the largest in
// the first and in the last second of the run.
TEST(TruckDynamics, StraightLineHoldsHeadingAndJointErrorsDoNotGrow) {
  StraightLineOptions o;
  const StraightLineResult r = runStraightLine(o);
  std::printf("straight line %s at %.1f km/h: %.2f m in %.3f s (final %.2f km/h), heading change %.4f deg, lateral "
              "drift %.4f m, roll %.4f deg\n",
              r.state.c_str(), 3.6 * r.initial_speed_m_s, r.distance_m, r.duration_s, 3.6 * r.final_speed_m_s,
              r.max_heading_change_deg, r.max_lateral_drift_m, r.max_roll_deg);
  std::printf("  joint position error: first second %.3g m (%s), last second %.3g m (%s)\n", r.joint_pos_first_m,
              r.worst_pos_joint_first.c_str(), r.joint_pos_last_m, r.worst_pos_joint_last.c_str());
  std::printf("  joint angle error: first second %.3g rad (%s), last second %.3g rad (%s)\n", r.joint_ang_first_rad,
              r.worst_ang_joint_first.c_str(), r.joint_ang_last_rad, r.worst_ang_joint_last.c_str());
  std::printf("  forward speed: %.2f km/h at release (tyre slip %.2f m/s), %.2f km/h after 0.1 s, %.2f km/h after "
              "1 s, %.2f km/h at the end\n",
              3.6 * r.v[0], r.release_tyre_slip_m_s, 3.6 * r.v.at(1), 3.6 * r.v.at(10), 3.6 * r.final_speed_m_s);
  std::printf("  engaged couplings |G w|: first %.3g rad/s, last %.3g rad/s\n", r.coupling_first_rad_s,
              r.coupling_last_rad_s);
  for (const auto& j : r.joints) {
    std::printf("    %-28s pos %.3g -> %.3g m, angle %.3g -> %.3g rad\n", j.name.c_str(), j.pos_first_m, j.pos_last_m,
                j.ang_first_rad, j.ang_last_rad);
  }

  EXPECT_NEAR(r.initial_speed_m_s, 60.0 / 3.6, 1e-6);
  EXPECT_GE(r.distance_m, o.distance_m);
  using namespace pass_bands;
  EXPECT_LT(r.max_heading_change_deg, kMaxHeadingChangeDeg);
  EXPECT_LT(r.joint_pos_first_m, kMaxJointErrorM);
  EXPECT_LT(r.joint_pos_last_m, kMaxJointErrorM);
  EXPECT_LE(r.joint_pos_last_m, kJointErrorGrowth * r.joint_pos_first_m + kJointErrorSlack);
  EXPECT_LT(r.joint_ang_first_rad, kMaxJointErrorRad);
  EXPECT_LT(r.joint_ang_last_rad, kMaxJointErrorRad);
  EXPECT_LE(r.joint_ang_last_rad, kJointErrorGrowth * r.joint_ang_first_rad + kJointErrorSlack);
  EXPECT_TRUE(passes(r, o.distance_m));
  for (const auto& j : r.joints) {  // joint by joint, too
    EXPECT_LE(j.pos_last_m, kJointErrorGrowth * j.pos_first_m + kJointErrorSlack) << j.name;
    EXPECT_LE(j.ang_last_rad, kJointErrorGrowth * j.ang_first_rad + kJointErrorSlack) << j.name;
  }
}

}  // namespace
}  // namespace berm_sim
