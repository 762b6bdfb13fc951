// rostest of berm_sim_node (issues #6, #29), run by test/ros/node.test:
// topics and their rates, /joint_states and ~odom, ~pause/~step/~reset with
// tf lookups after a reset, ~truck_cmd, bad requests and requests beyond the
// node's bounds. The tests share one node and are independent of their
// order (node.test shuffles them): each one that needs the node in a state
// puts it there (~pause, ~reset), and the streamed data of the first 0.6 s
// of the launch's run is captured once, by whichever test needs it first.
// The ~run_scenario run, the bag after SIGINT and render-bag are in
// test/ros/node_run.test (test_node_run.cpp): they end the node.
#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Clock.h>
#include <sensor_msgs/JointState.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_srvs/Trigger.h>
#include <tf2_msgs/TFMessage.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "berm_sim/RunScenario.h"
#include "berm_sim/Step.h"
#include "berm_sim/TruckCmd.h"
#include "berm_sim/WheelStates.h"
#include "rostest_util.h"

namespace {

const std::string kNode = "/berm_sim_node";

std::vector<berm_sim::WheelStates> g_wheels;
std::vector<double> g_particle_stamps;
std::vector<double> g_clock;
std::size_t g_particle_points = 0;
std::set<std::string> g_tf_children;
std::size_t g_tf_messages = 0, g_tf_max_transforms = 0;
std::vector<sensor_msgs::JointState> g_joints;
std::vector<nav_msgs::Odometry> g_odom;

void onWheels(const berm_sim::WheelStates::ConstPtr& m) { g_wheels.push_back(*m); }
void onParticles(const sensor_msgs::PointCloud2::ConstPtr& m) {
  g_particle_stamps.push_back(m->header.stamp.toSec());
  g_particle_points = m->width;
}
void onClock(const rosgraph_msgs::Clock::ConstPtr& m) { g_clock.push_back(m->clock.toSec()); }
void onTf(const tf2_msgs::TFMessage::ConstPtr& m) {
  for (const auto& t : m->transforms) g_tf_children.insert(t.child_frame_id);
  ++g_tf_messages;
  g_tf_max_transforms = std::max(g_tf_max_transforms, m->transforms.size());
}
void onJoints(const sensor_msgs::JointState::ConstPtr& m) { g_joints.push_back(*m); }
void onOdom(const nav_msgs::Odometry::ConstPtr& m) { g_odom.push_back(*m); }

using berm_sim_test::spinUntil;
bool trigger(const std::string& name, std::string* message = nullptr) {
  return berm_sim_test::trigger(kNode, name, message);
}

/// Subscribes to the node's streams once (every test may be the first) and
/// waits until the node's services are up and the streams connected.
void connect() {
  static bool connected = false;
  if (connected) return;
  ros::NodeHandle nh;
  static ros::Subscriber s1 = nh.subscribe(kNode + "/wheel_states", 1000, onWheels);
  static ros::Subscriber s2 = nh.subscribe(kNode + "/particles", 100, onParticles);
  static ros::Subscriber s3 = nh.subscribe("/clock", 5000, onClock);
  static ros::Subscriber s4 = nh.subscribe("/tf", 1000, onTf);
  static ros::Subscriber s5 = nh.subscribe("/joint_states", 1000, onJoints);
  static ros::Subscriber s6 = nh.subscribe(kNode + "/odom", 1000, onOdom);
  ASSERT_TRUE(berm_sim_test::waitUntilRunBuilt(kNode, 300)) << "the node's run was not built";
  ASSERT_TRUE(spinUntil([] { return s1.getNumPublishers() > 0 && s2.getNumPublishers() > 0 && s3.getNumPublishers() > 0 &&
                                    s4.getNumPublishers() > 0 && s5.getNumPublishers() > 0 && s6.getNumPublishers() > 0; },
                        30));
  connected = true;
}

/// What the streams carried during the first 0.6 s of the launch's run
/// (S2, 10 km/h), from a ~reset, unpaused, to a ~pause.
struct FirstRun {
  std::vector<berm_sim::WheelStates> wheels;
  std::vector<double> particle_stamps, clock;
  std::size_t particle_points = 0, tf_messages = 0, tf_max_transforms = 0;
  std::set<std::string> tf_children;
  std::vector<sensor_msgs::JointState> joints;
  std::vector<nav_msgs::Odometry> odom;
};

/// Runs and captures the first 0.6 s once; later calls return the capture.
/// Whatever an earlier test left (paused or not, a ~truck_cmd) ~reset clears.
const FirstRun& firstRun() {
  static FirstRun run;
  static bool done = false;
  if (done) return run;
  connect();
  EXPECT_TRUE(trigger("pause"));
  std::string msg;
  EXPECT_TRUE(trigger("reset", &msg)) << msg;
  spinUntil([] { return false; }, 0.5);  // drain what came before
  g_wheels.clear();
  g_particle_stamps.clear();
  g_clock.clear();
  g_tf_children.clear();
  g_tf_messages = g_tf_max_transforms = 0;
  g_joints.clear();
  g_odom.clear();
  EXPECT_TRUE(trigger("unpause"));
  EXPECT_TRUE(spinUntil([] { return !g_wheels.empty() && g_wheels.back().run_time >= 0.6; }, 300));
  EXPECT_TRUE(trigger("pause"));
  spinUntil([] { return false; }, 0.5);  // drain the queues
  run = FirstRun{g_wheels, g_particle_stamps, g_clock, g_particle_points, g_tf_messages, g_tf_max_transforms,
                 g_tf_children, g_joints, g_odom};
  done = true;
  return run;
}

// 1. /clock, /tf, ~wheel_states and ~particles at their configured rates (in
//    simulated time: output_rate 100 Hz, particles_rate 5 Hz).
TEST(BermSimNode, PublishesAtTheConfiguredRates) {
  const FirstRun& r = firstRun();
  ASSERT_GE(r.wheels.size(), 40u);
  for (std::size_t i = 1; i < r.wheels.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_NEAR(r.wheels[i].run_time - r.wheels[i - 1].run_time, 0.01, 1e-6);
    EXPECT_NEAR(r.wheels[i].header.stamp.toSec() - r.wheels[i - 1].header.stamp.toSec(), 0.01, 1e-6);
  }
  ASSERT_EQ(r.wheels.back().wheels.size(), 6u);
  for (const berm_sim::WheelState& w : r.wheels.back().wheels) EXPECT_EQ(w.name.rfind("tyre_", 0), 0u) << w.name;
  // The loaded truck rests on its tyres: the contact forces carry its weight.
  double f = 0.0;
  for (const berm_sim::WheelState& w : r.wheels.back().wheels) f += w.contact_force;
  EXPECT_NEAR(f, 629260.0 * 9.81, 0.15 * 629260.0 * 9.81);

  ASSERT_GE(r.particle_stamps.size(), 3u);
  for (std::size_t i = 1; i < r.particle_stamps.size(); ++i)
    EXPECT_NEAR(r.particle_stamps[i] - r.particle_stamps[i - 1], 0.2, 1e-6);
  EXPECT_GT(r.particle_points, 500u);

  // /clock never goes backwards; while no run steps (the berm generation,
  // paused) it repeats its value, so that time is valid for new nodes.
  ASSERT_GE(r.clock.size(), 500u);
  std::size_t advances = 0;
  for (std::size_t i = 1; i < r.clock.size(); ++i) {
    ASSERT_GE(r.clock[i], r.clock[i - 1]);
    advances += r.clock[i] > r.clock[i - 1];
  }
  EXPECT_GE(advances, 500u);
  EXPECT_GT(r.clock.front(), 0.0);
  for (const char* f : {"chassis", "dump_body", "tyre_front_left", "tyre_rear_right_outer"})
    EXPECT_TRUE(r.tf_children.count(f)) << f;
  // base_link is a frame link: on /tf_static, not /tf.
  EXPECT_FALSE(r.tf_children.count("base_link"));
  // One TFMessage per publication, every moving link in it.
  EXPECT_GE(r.tf_max_transforms, 19u);
  EXPECT_NEAR(double(r.tf_messages), double(r.wheels.size()), 0.1 * r.wheels.size() + 3);
}

// Issue #29 item 3: /joint_states carries rates (the wheels spin while the
// truck rolls) and ~odom the chassis's pose and twist, REP 105 frames.
TEST(BermSimNode, JointStatesAndOdometry) {
  const FirstRun& r = firstRun();
  ASSERT_FALSE(r.joints.empty());
  ASSERT_FALSE(r.odom.empty());
  const sensor_msgs::JointState& js = r.joints.back();
  ASSERT_EQ(js.name.size(), js.velocity.size());
  ASSERT_EQ(js.name.size(), js.position.size());
  const nav_msgs::Odometry& od = r.odom.back();
  EXPECT_EQ(od.header.frame_id, "odom");
  EXPECT_EQ(od.child_frame_id, "base_link");
  const double v = od.twist.twist.linear.x;  // 10 km/h forward, in base_link
  EXPECT_GT(v, 0.5 * 10 / 3.6);
  EXPECT_LT(v, 1.2 * 10 / 3.6);
  int wheels = 0;
  for (std::size_t i = 0; i < js.name.size(); ++i) {
    if (js.name[i].find("_wheel_") == std::string::npos) continue;
    ++wheels;
    // Rolling: spin = v / R (R about 1.97 m), about the axle's +y.
    EXPECT_NEAR(js.velocity[i], v / 1.97, 0.25 * v / 1.97) << js.name[i];
  }
  EXPECT_EQ(wheels, 6);
  bool spring_moves = false;
  for (const sensor_msgs::JointState& j : r.joints)
    for (std::size_t i = 0; i < j.name.size(); ++i)
      if (j.name[i].find("suspension") != std::string::npos && std::abs(j.velocity[i]) > 1e-4) spring_moves = true;
  EXPECT_TRUE(spring_moves);
  // ~odom's speed is the derivative of its pose.
  const nav_msgs::Odometry& a = r.odom[r.odom.size() - 11];
  const double dt = od.header.stamp.toSec() - a.header.stamp.toSec();
  EXPECT_NEAR((od.pose.pose.position.x - a.pose.pose.position.x) / dt, v, 0.05 * v);
}

// 4. ~pause / ~step / ~reset as documented; every wheel frame resolves in
//    tf after a reset, and /clock does not go backwards.
TEST(BermSimNode, PauseStepReset) {
  connect();
  ASSERT_TRUE(trigger("pause"));
  ASSERT_TRUE(trigger("reset"));  // a live run, whatever an earlier test left
  berm_sim::Step st;
  st.request.steps = 10;
  ASSERT_TRUE(ros::service::call(kNode + "/step", st));
  ASSERT_TRUE(st.response.success) << st.response.message;
  const double t1 = st.response.sim_time;
  ASSERT_TRUE(ros::service::call(kNode + "/step", st));
  ASSERT_TRUE(st.response.success);
  EXPECT_NEAR(st.response.sim_time - t1, 10 * 1e-3, 1e-9);

  spinUntil([] { return false; }, 0.3);
  const double clock_before = g_clock.back();
  std::string msg;
  ASSERT_TRUE(trigger("reset", &msg)) << msg;
  st.request.steps = 1;
  ASSERT_TRUE(ros::service::call(kNode + "/step", st));
  EXPECT_NEAR(st.response.sim_time, 1e-3, 1e-9);  // the run restarted
  spinUntil([&] { return g_clock.back() > clock_before; }, 10);
  EXPECT_GT(g_clock.back(), clock_before);

  tf2_ros::Buffer buffer;
  tf2_ros::TransformListener listener(buffer);
  st.request.steps = 20;  // publish a few more frames
  ASSERT_TRUE(ros::service::call(kNode + "/step", st));
  // (No ros::Duration timeouts: the node is paused, so sim time stands still.)
  for (const char* f : {"tyre_front_left", "tyre_front_right", "tyre_rear_left_outer", "tyre_rear_left_inner",
                        "tyre_rear_right_inner", "tyre_rear_right_outer", "base_link"}) {
    std::string err;
    EXPECT_TRUE(spinUntil([&] { return buffer.canTransform("world", f, ros::Time(0), &err); }, 10.0)) << f << ": " << err;
  }
}

/// After a ~reset: steps the paused node `n` steps and returns the mean
/// wheel-centre speed of the ~wheel_states published at the last one.
double meanWheelSpeedAfter(int n) {
  berm_sim::Step st;
  st.request.steps = n;
  EXPECT_TRUE(ros::service::call(kNode + "/step", st));
  EXPECT_TRUE(st.response.success) << st.response.message;
  const double t = n * 1e-3;
  EXPECT_TRUE(spinUntil([&] { return !g_wheels.empty() && std::abs(g_wheels.back().run_time - t) < 1e-9; }, 10));
  double v = 0.0;
  for (const auto& w : g_wheels.back().wheels)
    v += std::sqrt(w.velocity.x * w.velocity.x + w.velocity.y * w.velocity.y + w.velocity.z * w.velocity.z);
  return v / g_wheels.back().wheels.size();
}

// ~truck_cmd: a drive torque (the node engages the gear) speeds the truck
// up, a brake torque slows it down, and ~reset starts without a command:
// the same run as the one never commanded, to the bit.
TEST(BermSimNode, TruckCmdDrivesBrakesAndAResetClearsIt) {
  connect();
  ASSERT_TRUE(trigger("pause"));
  ros::NodeHandle nh;
  ros::Publisher cmd = nh.advertise<berm_sim::TruckCmd>(kNode + "/truck_cmd", 1, true);
  ASSERT_TRUE(spinUntil([&] { return cmd.getNumSubscribers() > 0; }, 10));
  const auto command = [&](double drive, double brake) {
    berm_sim::TruckCmd c;
    c.drive_torque = drive;
    c.brake_torque = brake;
    cmd.publish(c);
    spinUntil([] { return false; }, 0.5);  // the node takes it while paused
  };
  const int n = 200;
  ASSERT_TRUE(trigger("reset"));
  const double idle = meanWheelSpeedAfter(n);
  ASSERT_TRUE(trigger("reset"));
  command(20e3, 0.0);
  const double driven = meanWheelSpeedAfter(n);
  ASSERT_TRUE(trigger("reset"));
  command(0.0, 3e6);
  const double braked = meanWheelSpeedAfter(n);
  ASSERT_TRUE(trigger("reset"));
  const double again = meanWheelSpeedAfter(n);
  std::printf("truck_cmd after %d steps: idle %.4f, drive 20 kN m %.4f, brake 3 MN m %.4f, after reset %.4f m/s\n", n,
              idle, driven, braked, again);
  // 20 kN m through gear 2 and final drive 19.5: 0.59 m/s^2 once engaged
  // (0.12 m/s in 0.2 s); the brake bites as the tyres wind up.
  EXPECT_GT(driven - idle, 0.05);
  EXPECT_LT(braked - idle, -0.05);
  EXPECT_EQ(again, idle);  // the command did not outlive the reset
}

// 5. Bad requests get a clear error and the node keeps running.
TEST(BermSimNode, RefusesBadRequests) {
  connect();
  berm_sim::RunScenario rs;
  rs.request.scenario = "S9";
  ASSERT_TRUE(ros::service::call(kNode + "/run_scenario", rs));
  EXPECT_FALSE(rs.response.success);
  EXPECT_NE(rs.response.message.find("~scenario must be S1, S2, S3 or S4"), std::string::npos) << rs.response.message;
  rs.request.scenario = "S2";
  rs.request.speed_kmh = 500;
  ASSERT_TRUE(ros::service::call(kNode + "/run_scenario", rs));
  EXPECT_FALSE(rs.response.success);
  EXPECT_NE(rs.response.message.find("speed_kmh"), std::string::npos) << rs.response.message;
  rs.request.speed_kmh = 10;
  rs.request.berm_file = "/nonexistent/berm.berm";
  ASSERT_TRUE(ros::service::call(kNode + "/run_scenario", rs));
  EXPECT_FALSE(rs.response.success);
  EXPECT_NE(rs.response.message.find("berm_file"), std::string::npos) << rs.response.message;
  berm_sim::Step st;
  st.request.steps = 0;
  ASSERT_TRUE(ros::service::call(kNode + "/step", st));
  EXPECT_FALSE(st.response.success);
  ASSERT_TRUE(trigger("unpause"));
  st.request.steps = 5;
  ASSERT_TRUE(ros::service::call(kNode + "/step", st));
  EXPECT_FALSE(st.response.success);  // not paused
  EXPECT_TRUE(trigger("pause"));      // still alive
}

// 6. A request beyond the node's bounds (~max_sim_time_s 60 s, ~max_particles
//    20000 in node.test) is refused before it runs, naming the bound (#30:
//    anyone who reaches the master could start runs of hours).
TEST(BermSimNode, RefusesRequestsBeyondItsBounds) {
  connect();
  berm_sim::RunScenario rs;
  rs.request.max_time = 61;
  ASSERT_TRUE(ros::service::call(kNode + "/run_scenario", rs));
  EXPECT_FALSE(rs.response.success);
  EXPECT_NE(rs.response.message.find("~max_sim_time_s"), std::string::npos) << rs.response.message;
  rs.request.max_time = 4;
  rs.request.length = 200;  // ~51,000 particles at coarse, ~410,000 at full
  rs.request.resolution = "full";
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_TRUE(ros::service::call(kNode + "/run_scenario", rs));
  EXPECT_FALSE(rs.response.success);
  EXPECT_NE(rs.response.message.find("~max_particles (20000)"), std::string::npos) << rs.response.message;
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 10.0);  // nothing generated
  EXPECT_TRUE(trigger("pause"));  // still alive
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_berm_sim_node");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
