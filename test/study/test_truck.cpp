// The CAT 797F truck model (issue 3): structure, static weight distribution
// (model.md Table 5) and coast-down (model.md section 3), reduced in time;
// `berm_sim validate` runs the full versions.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include "berm_sim/assets/asset_error.h"
#include "berm_sim/study/pass_bands.h"
#include "berm_sim/study/truck_validation.h"

namespace berm_sim {
namespace {

TruckScene loadedScene() {
  TruckSceneOptions so;
  so.world = truckWorldSettings();
  return makeTruckScene(so);
}

// model.md Tables 2 and 3: 20 bodies, 105 DoF, 22 constraints removing 95.
TEST(Truck, CountsBodiesConstraintsAndDof) {
  TruckScene sc = loadedScene();
  const Truck& t = sc.truck;
  EXPECT_EQ(t.bodies().size(), 20u);
  EXPECT_EQ(t.coordinates(), 105);
  EXPECT_EQ(t.constraintCount(TruckConstraintRole::BodyLock), 1);
  EXPECT_EQ(t.constraintCount(TruckConstraintRole::Suspension), 4);
  EXPECT_EQ(t.constraintCount(TruckConstraintRole::WheelAxle), 6);
  EXPECT_EQ(t.constraintCount(TruckConstraintRole::TyreHub), 6);
  EXPECT_EQ(t.constraintCount(TruckConstraintRole::Coupling), 3);
  EXPECT_EQ(t.constraintCount(TruckConstraintRole::Other), 0);
  EXPECT_EQ(t.removedDof(), 95);
  EXPECT_EQ(t.coordinates() - t.removedDof(), 10);
  std::printf("truck: %zu bodies, %d coordinates, 22 constraints removing %d (Table 3 count): %d DoF; "
              "rank of the equality Jacobian leaves %d\n",
              t.bodies().size(), t.coordinates(), t.removedDof(), t.coordinates() - t.removedDof(),
              sc.world->multibodyDof());
  EXPECT_NEAR(t.totalMass(), 629260.0, 1.0);  // Table 2: 269.26 t + 360 t
}

// Link frames (tf in the ROS node): at the zero configuration each link's
// frame relative to the root is the product of the URDF joint origins along
// its chain, whether its body sits at a shifted centre of mass (the loaded
// dump body) or is a 1-DoF shaft.
TEST(Truck, LinkFramesFollowTheUrdfChain) {
  TruckScene sc = loadedScene();
  const RobotModel& m = sc.model;
  std::vector<Pose> fk(m.links.size());
  for (std::size_t i = 1; i < m.links.size(); ++i) {
    const UrdfJoint& j = m.joints[i - 1];
    fk[static_cast<std::size_t>(m.linkIndex(j.child))] = fk[static_cast<std::size_t>(m.linkIndex(j.parent))] * j.origin;
  }
  const Pose root = sc.truck.linkPose(*sc.world, 0);
  ASSERT_EQ(sc.truck.links().size(), m.links.size());
  for (std::size_t i = 0; i < m.links.size(); ++i) {
    SCOPED_TRACE(m.links[i].name);
    const Pose rel = root.inverse() * sc.truck.linkPose(*sc.world, i);
    EXPECT_LT((rel.pos - fk[i].pos).norm(), 1e-9);
    EXPECT_LT(rel.rot.angularDistance(fk[i].rot), 1e-9);
  }
  EXPECT_THROW(sc.truck.linkPose(*sc.world, m.links.size()), std::out_of_range);
}

// Static equilibrium (the same run as `berm_sim validate truck-static`):
// axle loads within 5 % of Table 5, front share within 2 percentage points,
// ground forces balancing the weight.
TEST(Truck, StaticWeightDistributionMatchesTable5) {
  TruckStaticOptions o;
  for (const AxleLoads& a : runTruckStatic(o)) {
    const double table_pct = 100.0 * a.table_front_kN / (a.table_front_kN + a.table_rear_kN);
    std::printf("truck-static %s: front %.1f kN (Table 5 %.0f), rear %.1f kN (%.0f), front %.2f %% (%.2f %%), "
                "total/weight %.5f, max speed %.1e m/s\n",
                a.state.c_str(), a.front_kN, a.table_front_kN, a.rear_kN, a.table_rear_kN, a.front_pct, table_pct,
                a.total_kN / a.weight_kN, a.max_speed_m_s);
    EXPECT_NEAR(a.front_kN / a.table_front_kN, 1.0, pass_bands::kAxleLoadTolerance) << a.state;
    EXPECT_NEAR(a.rear_kN / a.table_rear_kN, 1.0, pass_bands::kAxleLoadTolerance) << a.state;
    EXPECT_NEAR(a.front_pct, table_pct, pass_bands::kFrontShareTolerancePts) << a.state;
    EXPECT_TRUE(passes(a)) << a.state;
    EXPECT_NEAR(a.total_kN / a.weight_kN, 1.0, 0.005) << a.state;  // force balance
    EXPECT_LT(a.max_speed_m_s, 0.01) << a.state;
  }
}

// Coast-down (reduced to 5 s; the full 20 s run is `berm_sim validate
// coast-down`): the speed falls linearly, the truck holds its heading, and
// the deceleration is what the two-body tyre's radial damping and the tyres'
// rolling resistance dissipate. Rolling at w = v / R with the static radial
// deflection d_i = N_i / k_r, the tyre frame turns against the hub's at
// relative speed w d_i, so the damper c_r takes P = c_r (w d_i)^2 per tyre:
// resistance c_r v sum(d_i^2) / R^2. The rolling resistance moment f_r R N_i
// of each tyre adds f_r sum(N_i) = f_r m g. Deceleration: the sum over
// (m + sum J_wheel / R^2).
TEST(Truck, CoastDownIsLinearAndMatchesTyreDamping) {
  CoastDownOptions o;
  o.duration_s = 5.0;
  o.settle_s = 0.5;
  o.transient_s = 3.0;
  const CoastDownResult r = runCoastDown(o);

  TruckScene sc = loadedScene();
  const Truck& t = sc.truck;
  const double kr = 27e6, cr = 0.6e6, R = 2.01, g = 9.81;  // model.md Table 4, tyre radius
  // Table 5 loads of the loaded truck: front axle 2 tyres, rear axle 4.
  const double n_front = 2123e3 / 2, n_rear = 4056e3 / 4;
  const double sum_d2 = 2 * std::pow(n_front / kr, 2) + 4 * std::pow(n_rear / kr, 2);
  double j_wheels = 0.0;  // hub + tyre spin inertia about the axle (y)
  for (const char* w : {"front_left", "front_right", "rear_left_outer", "rear_left_inner", "rear_right_inner",
                        "rear_right_outer"}) {
    j_wheels += sc.world->body(t.body(std::string("tyre_") + w)).inertia(1, 1);
    j_wheels += sc.world->body(t.body(std::string("hub_") + w)).inertia(1, 1);
  }
  const double v_mean = 0.5 * (r.initial_speed_m_s + r.final_speed_m_s);
  const double fr = sc.config.terrain_rolling_resistance;
  const double m_eff = t.totalMass() + j_wheels / (R * R);
  const double decel_damping = cr * v_mean * sum_d2 / (R * R) / m_eff;
  const double decel_rolling = fr * t.totalMass() * g / m_eff;
  const double expected_pct = 100.0 * (decel_damping + decel_rolling) / g;
  std::printf("coast-down (5 s): %.2f -> %.2f km/h, rolling resistance %.3f %% of weight (estimate %.3f %%: tyre "
              "damping %.3f %% + f_r %.4f %.3f %%), R^2 %.5f, heading change %.3f deg\n",
              3.6 * r.initial_speed_m_s, 3.6 * r.final_speed_m_s, r.rolling_resistance_pct, expected_pct,
              100.0 * decel_damping / g, fr, 100.0 * decel_rolling / g, r.r2, r.max_heading_change_deg);
  EXPECT_GT(fr, 0.0) << "config/truck.yaml gives the tyres no rolling resistance";
  EXPECT_NEAR(r.initial_speed_m_s, 50.0 / 3.6, 0.05);
  EXPECT_GT(r.r2, pass_bands::kCoastDownMinR2);
  EXPECT_NEAR(r.rolling_resistance_pct / expected_pct, 1.0, 0.1);
  EXPECT_LT(r.max_heading_change_deg, 0.5);
}

std::string writeTemp(const std::string& name, const std::string& text) {
  const std::string path = testing::TempDir() + name;
  std::ofstream(path) << text;
  return path;
}

// Bad extension files name the file and the key.
TEST(Truck, ConfigErrorsNameFileAndKey) {
  const std::string urdf = std::string(BERM_SIM_SOURCE_DIR) + "/urdf/cat797f.urdf";
  auto expectError = [&](const std::string& yaml, const std::string& key, const std::string& what) {
    const std::string f = writeTemp("truck_bad.yaml", "format: berm_sim_truck/1\nurdf: " + urdf + "\n" + yaml);
    TruckSceneOptions so;
    so.config_file = f;
    try {
      makeTruckScene(so);
      ADD_FAILURE() << "no error for: " << yaml;
    } catch (const AssetError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(f), std::string::npos) << msg;
      EXPECT_NE(msg.find(key), std::string::npos) << msg;
      EXPECT_NE(msg.find(what), std::string::npos) << msg;
      std::printf("error: %s\n", msg.c_str());
    }
  };
  expectError("springs:\n  front_suspension_left: {stiffness: -1.0}\nload_states: {loaded: {}}\n",
              "springs.front_suspension_left.stiffness", "positive");
  expectError("springs:\n  no_such_joint: {stiffness: 1.0}\nload_states: {loaded: {}}\n", "springs.no_such_joint",
              "no such joint");
  expectError("compliant_joints:\n  front_wheel_left: {stiffness: [1, 1, 1, 1, 1, 1], damping: [0, 0, 0, 0, 0, 0]}\n"
              "load_states: {loaded: {}}\n",
              "compliant_joints.front_wheel_left", "fixed joint");
  // Springs on the URDF's three struts (the fourth is a loop joint, absent here).
  const std::string springs =
      "springs:\n  front_suspension_left: {stiffness: 2.6e+07}\n  front_suspension_right: {stiffness: 2.6e+07}\n"
      "  rear_suspension_left: {stiffness: 5.2e+07}\n";
  expectError(springs + "load_states: {empty: {}}\n", "load_states", "no load state 'loaded'");
  // Issue #30: a prismatic joint without a spring-damper was accepted and
  // became a free slider: the URDF's, and one of loop_joints.
  expectError("springs:\n  front_suspension_left: {stiffness: 2.6e+07}\n  rear_suspension_left: {stiffness: 5.2e+07}\n"
              "load_states: {loaded: {}}\n",
              "springs.front_suspension_right", "prismatic joint 'front_suspension_right' has no spring");
  expectError(springs +
                  "loop_joints:\n  rear_suspension_right: {type: prismatic, parent: chassis, child: rear_bogie, "
                  "origin: {xyz: [0.0, -1.35, 2.01], rpy: [0.0, 0.0, 0.0]}, axis: [0.0, 0.0, 1.0]}\n"
                  "load_states: {loaded: {}}\n",
              "springs.rear_suspension_right", "prismatic joint 'rear_suspension_right' has no spring");
  expectError("load_states: {loaded: {}}\nterrain_contact: {elasticity: 1e10, frction: 0.8}\n", "terrain_contact",
              "frction");
}

}  // namespace
}  // namespace berm_sim
