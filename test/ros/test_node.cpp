// rostest of berm_sim_node (issues #6, #29), run by test/ros/node.test:
// topics and their rates, ~pause/~step/~reset with tf lookups after a reset,
// ~truck_cmd, bad requests, ~run_scenario against the command line, and the bag after
// the node was stopped with SIGINT. The tests run in this order and share
// the node.
#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <rosgraph_msgs/Clock.h>
#include <sensor_msgs/JointState.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_srvs/Trigger.h>
#include <tf2_msgs/TFMessage.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "berm_sim/RunScenario.h"
#include "berm_sim/Step.h"
#include "berm_sim/TruckCmd.h"
#include "berm_sim/WheelStates.h"
#include "berm_sim/ros/ros_convert.h"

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
std::size_t g_wheels_test1 = 0, g_particles_test1 = 0;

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

int g_resets = 0;  // ~reset calls that succeeded: the bag the node records into

bool trigger(const std::string& name, std::string* message = nullptr) {
  std_srvs::Trigger t;
  if (!ros::service::waitForService(kNode + "/" + name, ros::Duration(120))) return false;
  if (!ros::service::call(kNode + "/" + name, t)) return false;
  if (message) *message = t.response.message;
  if (name == "reset" && t.response.success) ++g_resets;
  return t.response.success;
}

/// Spins (wall time) until `done` or the timeout.
template <class F>
bool spinUntil(F done, double timeout_s) {
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(timeout_s);
  while (ros::ok() && ros::WallTime::now() < end) {
    ros::spinOnce();
    if (done()) return true;
    ros::WallDuration(0.005).sleep();
  }
  return done();
}

// 1. /clock, /tf, ~wheel_states and ~particles at their configured rates (in
//    simulated time: output_rate 100 Hz, particles_rate 5 Hz).
TEST(BermSimNode, PublishesAtTheConfiguredRates) {
  // The subscriptions live on for the later tests (/clock after ~reset).
  ros::NodeHandle nh;
  static ros::Subscriber s1 = nh.subscribe(kNode + "/wheel_states", 1000, onWheels);
  static ros::Subscriber s2 = nh.subscribe(kNode + "/particles", 100, onParticles);
  static ros::Subscriber s3 = nh.subscribe("/clock", 5000, onClock);
  static ros::Subscriber s4 = nh.subscribe("/tf", 1000, onTf);
  static ros::Subscriber s5 = nh.subscribe("/joint_states", 1000, onJoints);
  static ros::Subscriber s6 = nh.subscribe(kNode + "/odom", 1000, onOdom);
  ASSERT_TRUE(ros::service::waitForService(kNode + "/unpause", ros::Duration(180)));
  // Let the subscriptions connect before the node starts stepping.
  spinUntil([] { return s1.getNumPublishers() > 0 && s2.getNumPublishers() > 0 && s3.getNumPublishers() > 0; }, 30);
  ASSERT_TRUE(trigger("unpause"));
  ASSERT_TRUE(spinUntil([] { return !g_wheels.empty() && g_wheels.back().run_time >= 0.6; }, 300));
  ASSERT_TRUE(trigger("pause"));
  spinUntil([] { return false; }, 0.5);  // drain the queues

  g_wheels_test1 = g_wheels.size();
  g_particles_test1 = g_particle_stamps.size();
  ASSERT_GE(g_wheels.size(), 40u);
  for (std::size_t i = 1; i < g_wheels.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_NEAR(g_wheels[i].run_time - g_wheels[i - 1].run_time, 0.01, 1e-6);
    EXPECT_NEAR(g_wheels[i].header.stamp.toSec() - g_wheels[i - 1].header.stamp.toSec(), 0.01, 1e-6);
  }
  ASSERT_EQ(g_wheels.back().wheels.size(), 6u);
  for (const berm_sim::WheelState& w : g_wheels.back().wheels) EXPECT_EQ(w.name.rfind("tyre_", 0), 0u) << w.name;
  // The loaded truck rests on its tyres: the contact forces carry its weight.
  double f = 0.0;
  for (const berm_sim::WheelState& w : g_wheels.back().wheels) f += w.contact_force;
  EXPECT_NEAR(f, 629260.0 * 9.81, 0.15 * 629260.0 * 9.81);

  ASSERT_GE(g_particle_stamps.size(), 3u);
  for (std::size_t i = 1; i < g_particle_stamps.size(); ++i)
    EXPECT_NEAR(g_particle_stamps[i] - g_particle_stamps[i - 1], 0.2, 1e-6);
  EXPECT_GT(g_particle_points, 500u);

  // /clock never goes backwards; while no run steps (the berm generation,
  // paused) it repeats its value, so that time is valid for new nodes.
  ASSERT_GE(g_clock.size(), 500u);
  std::size_t advances = 0;
  for (std::size_t i = 1; i < g_clock.size(); ++i) {
    ASSERT_GE(g_clock[i], g_clock[i - 1]);
    advances += g_clock[i] > g_clock[i - 1];
  }
  EXPECT_GE(advances, 500u);
  EXPECT_GT(g_clock.front(), 0.0);
  for (const char* f : {"chassis", "dump_body", "tyre_front_left", "tyre_rear_right_outer"})
    EXPECT_TRUE(g_tf_children.count(f)) << f;
  // base_link is a frame link: on /tf_static, not /tf.
  EXPECT_FALSE(g_tf_children.count("base_link"));
  // One TFMessage per publication, every moving link in it.
  EXPECT_GE(g_tf_max_transforms, 19u);
  EXPECT_NEAR(double(g_tf_messages), double(g_wheels.size()), 0.1 * g_wheels.size() + 3);
}

// Issue #29 item 3: /joint_states carries rates (the wheels spin while the
// truck rolls) and ~odom the chassis's pose and twist, REP 105 frames.
TEST(BermSimNode, JointStatesAndOdometry) {
  ASSERT_FALSE(g_joints.empty());
  ASSERT_FALSE(g_odom.empty());
  const sensor_msgs::JointState& js = g_joints.back();
  ASSERT_EQ(js.name.size(), js.velocity.size());
  ASSERT_EQ(js.name.size(), js.position.size());
  const nav_msgs::Odometry& od = g_odom.back();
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
  for (const sensor_msgs::JointState& j : g_joints)
    for (std::size_t i = 0; i < j.name.size(); ++i)
      if (j.name[i].find("suspension") != std::string::npos && std::abs(j.velocity[i]) > 1e-4) spring_moves = true;
  EXPECT_TRUE(spring_moves);
  // ~odom's speed is the derivative of its pose.
  const nav_msgs::Odometry& a = g_odom[g_odom.size() - 11];
  const double dt = od.header.stamp.toSec() - a.header.stamp.toSec();
  EXPECT_NEAR((od.pose.pose.position.x - a.pose.pose.position.x) / dt, v, 0.05 * v);
}

// 4. ~pause / ~step / ~reset as documented; every wheel frame resolves in
//    tf after a reset, and /clock does not go backwards.
TEST(BermSimNode, PauseStepReset) {
  ASSERT_TRUE(trigger("pause"));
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

// 2. ~run_scenario gives the verdict and stopping position of the command
//    line run of the same parameters.
TEST(BermSimNode, RunScenarioMatchesTheCommandLine) {
  berm_sim::RunScenario rs;
  rs.request.scenario = "S1";
  rs.request.berm = "tri";
  rs.request.height = 2;
  rs.request.length = 6;
  rs.request.speed_kmh = 5;
  rs.request.max_time = 4;
  ASSERT_TRUE(ros::service::call(kNode + "/run_scenario", rs));
  ASSERT_TRUE(rs.response.success) << rs.response.message;
  const berm_sim::RunResult& r = rs.response.result;

  const std::string cmd = std::string(BERM_SIM_CLI) +
                          " run --scenario S1 --berm tri --height 2 --length 6 --speed-kmh 5 --max-time 4 --json"
                          " --out /tmp/berm_sim_rostest_cli_" + std::to_string(::getpid()) + " 2>/dev/null";
  FILE* p = ::popen(cmd.c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::string out;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  ASSERT_EQ(::pclose(p), 0) << out;
  auto number = [&](const std::string& key) {
    const std::size_t k = out.find("\"" + key + "\": ");
    return k == std::string::npos ? NAN : std::atof(out.c_str() + k + key.size() + 4);
  };
  const bool cli_stopped = out.find("\"stopped\": true") != std::string::npos;
  const bool cli_c1 = out.find("\"passed_c1\": true") != std::string::npos;
  EXPECT_EQ(r.stopped, cli_stopped);
  EXPECT_EQ(r.passed_c1, cli_c1);
  const double x_cli = number("max_wheel_pos_m");
  EXPECT_NEAR(r.max_wheel_pos_m, x_cli, 0.01 * std::abs(x_cli)) << out;
  EXPECT_EQ(r.particles, static_cast<unsigned>(number("particles")));
}

// 3. The bag holds the expected topics and counts and reopens after the node
//    was stopped with SIGINT.
TEST(BermSimNode, BagIsWholeAfterSigint) {
  ros::NodeHandle nh, pnh("~");
  int pid = 0;
  ASSERT_TRUE(nh.getParam(kNode + "/pid", pid));
  std::string bag;
  ASSERT_TRUE(pnh.getParam("bag", bag));
  ASSERT_EQ(::kill(pid, SIGINT), 0);
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(60);
  while (::kill(pid, 0) == 0 && ros::WallTime::now() < end) ros::WallDuration(0.05).sleep();
  ASSERT_NE(::kill(pid, 0), 0) << "the node did not exit on SIGINT";

  // The first bag was closed at the first ~reset; the last one, which the
  // ~run_scenario run went into, by the SIGINT.
  ASSERT_GE(g_resets, 1);
  for (const std::string& file : {bag, berm_sim::resetBagName(bag, g_resets)}) {
    SCOPED_TRACE(file);
    rosbag::Bag b;
    ASSERT_NO_THROW(b.open(file, rosbag::bagmode::Read));
    std::map<std::string, std::size_t> count;
    rosbag::View v(b);
    for (const rosbag::MessageInstance& m : v) {
      ++count[m.getTopic()];
      EXPECT_GT(m.getTime(), ros::TIME_MIN);
    }
    EXPECT_GE(count["/tf_static"], 1u);
    EXPECT_GE(count[kNode + "/berm"], 1u);
    EXPECT_GT(count[kNode + "/wheel_states"], 0u);
    EXPECT_EQ(count["/tf"], count[kNode + "/wheel_states"]);
    EXPECT_EQ(count["/joint_states"], count[kNode + "/wheel_states"]);
    EXPECT_EQ(count[kNode + "/solver_stats"], count[kNode + "/wheel_states"]);
    EXPECT_GT(count[kNode + "/particles"], 0u);
    if (file == bag) {
      // Everything test 1 received was recorded (decimation 1).
      EXPECT_GE(count[kNode + "/wheel_states"], g_wheels_test1);
      EXPECT_GE(count[kNode + "/particles"], g_particles_test1);
    } else {
      EXPECT_EQ(count[kNode + "/result"], 1u);  // the ~run_scenario run ended in it
    }
    b.close();
  }
}

// Issue #7, test 4: re-rendering the first bag gives one frame per 1 / fps
// of bag time from its first to its last /tf message.
TEST(BermSimNode, RenderBagGivesTheExpectedFrames) {
  ros::NodeHandle pnh("~");
  std::string bag;
  ASSERT_TRUE(pnh.getParam("bag", bag));
  double first = -1.0, last = -1.0;
  {
    rosbag::Bag b(bag, rosbag::bagmode::Read);
    rosbag::View v(b, rosbag::TopicQuery(std::vector<std::string>{"/tf"}));
    for (const rosbag::MessageInstance& m : v) {
      if (first < 0.0) first = m.getTime().toSec();
      last = m.getTime().toSec();
    }
  }
  ASSERT_GT(last, first);
  const double fps = 20.0;
  const int expect = static_cast<int>(std::floor((last - first) * fps + 1e-6)) + 1;
  const std::string out = "/tmp/berm_sim_rostest_frames_" + std::to_string(::getpid());
  std::system(("rm -rf " + out).c_str());
  const std::string cmd = std::string(BERM_SIM_CLI) + " render-bag " + bag + " --out " + out +
                          " --fps 20 --size 320x180 --camera side";
  FILE* p = ::popen(cmd.c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::string text;
  char buf[1024];
  while (std::fgets(buf, sizeof buf, p)) text += buf;
  ASSERT_EQ(::pclose(p), 0) << text;
  EXPECT_NE(text.find("\"frames\": " + std::to_string(expect) + ","), std::string::npos) << text << " expected " << expect;
  int files = 0;
  for (int i = 0; i < expect + 5; ++i) {
    char name[64];
    std::snprintf(name, sizeof name, "/frame_%05d.png", i);
    if (FILE* f = std::fopen((out + name).c_str(), "rb")) {
      ++files;
      std::fclose(f);
    }
  }
  EXPECT_EQ(files, expect);
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_berm_sim_node");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
