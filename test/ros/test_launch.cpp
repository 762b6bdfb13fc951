// rostest of launch/scenario.launch (issue #29 items 2-6, run by
// test/ros/launch.test): the ~run_scenario action's feedback, result, bag
// and cancel, goals refused with a clear message, /joint_states rates while
// rolling, ~odom against /tf, ~status and /diagnostics. Each test sends its
// own goal(s), so they pass in any order (--gtest_shuffle).
#include <actionlib/client/simple_action_client.h>
#include <diagnostic_msgs/DiagnosticArray.h>
#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/JointState.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <visualization_msgs/MarkerArray.h>

#include <cmath>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "berm_sim/NodeStatus.h"
#include "berm_sim/RunScenarioAction.h"

namespace {

const std::string kNode = "/berm_sim_node";
using Client = actionlib::SimpleActionClient<berm_sim::RunScenarioAction>;

std::mutex g_mu;
std::vector<berm_sim::RunScenarioFeedback> g_feedback;
std::vector<sensor_msgs::JointState> g_joints;
std::vector<nav_msgs::Odometry> g_odom;
std::vector<diagnostic_msgs::DiagnosticArray> g_diag;
berm_sim::NodeStatus g_status;

void onFeedback(const berm_sim::RunScenarioFeedbackConstPtr& f) {
  std::lock_guard<std::mutex> l(g_mu);
  g_feedback.push_back(*f);
}
void onJoints(const sensor_msgs::JointState::ConstPtr& m) {
  std::lock_guard<std::mutex> l(g_mu);
  g_joints.push_back(*m);
}
void onOdom(const nav_msgs::Odometry::ConstPtr& m) {
  std::lock_guard<std::mutex> l(g_mu);
  g_odom.push_back(*m);
}
void onDiag(const diagnostic_msgs::DiagnosticArray::ConstPtr& m) {
  std::lock_guard<std::mutex> l(g_mu);
  g_diag.push_back(*m);
}
void onStatus(const berm_sim::NodeStatus::ConstPtr& m) {
  std::lock_guard<std::mutex> l(g_mu);
  g_status = *m;
}

template <class F>
bool waitFor(F done, double timeout_s) {
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(timeout_s);
  while (ros::ok() && ros::WallTime::now() < end) {
    {
      std::lock_guard<std::mutex> l(g_mu);
      if (done()) return true;
    }
    ros::WallDuration(0.01).sleep();
  }
  std::lock_guard<std::mutex> l(g_mu);
  return done();
}

Client& client() {
  static std::unique_ptr<Client> c;
  if (!c) {
    c = std::make_unique<Client>(kNode + "/run_scenario", false);
    EXPECT_TRUE(c->waitForServer(ros::Duration(300)));
  }
  return *c;
}

/// The launch's run (S2, a 5 m Tri berm H 2 m, 5 km/h) with its own time
/// limit, recorded: the goal's set fields only.
berm_sim::RunScenarioGoal shortGoal(double max_time) {
  berm_sim::RunScenarioGoal g;
  g.has_max_time = true;
  g.max_time = max_time;
  g.has_record = true;
  g.record = true;
  return g;
}

void clearAll() {
  std::lock_guard<std::mutex> l(g_mu);
  g_feedback.clear();
  g_joints.clear();
  g_odom.clear();
}

class Launch : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    static ros::NodeHandle nh;
    static ros::Subscriber a = nh.subscribe("/joint_states", 2000, onJoints);
    static ros::Subscriber b = nh.subscribe(kNode + "/odom", 2000, onOdom);
    static ros::Subscriber c = nh.subscribe("/diagnostics", 100, onDiag);
    static ros::Subscriber d = nh.subscribe(kNode + "/status", 100, onStatus);
  }
};

// The action: feedback every 0.5 s simulated with growing run time, the
// result of the run, and the run's own bag, indexed.
TEST_F(Launch, ActionGivesFeedbackAndTheResultAndItsOwnBag) {
  clearAll();
  Client& c = client();
  c.sendGoal(shortGoal(1.0), Client::SimpleDoneCallback(), Client::SimpleActiveCallback(), onFeedback);
  ASSERT_TRUE(c.waitForResult(ros::Duration(600)));
  ASSERT_EQ(c.getState(), actionlib::SimpleClientGoalState::SUCCEEDED) << c.getState().getText();
  const auto res = c.getResult();
  EXPECT_TRUE(res->success) << res->message;
  EXPECT_EQ(res->result.end_reason, "time_limit");
  EXPECT_NEAR(res->result.speed_kmh, 5.0, 1e-9);
  std::vector<double> times;
  {
    std::lock_guard<std::mutex> l(g_mu);
    for (const auto& f : g_feedback)
      if (f.state == berm_sim::NodeStatus::RUNNING) times.push_back(f.run_time);
  }
  ASSERT_GE(times.size(), 2u);
  for (std::size_t i = 1; i < times.size(); ++i) EXPECT_NEAR(times[i] - times[i - 1], 0.5, 0.002);
  ASSERT_FALSE(res->bag.empty());
  rosbag::Bag b;
  ASSERT_NO_THROW(b.open(res->bag, rosbag::bagmode::Read)) << res->bag;
  std::map<std::string, int> n;
  for (const rosbag::MessageInstance& m : rosbag::View(b)) ++n[m.getTopic()];
  EXPECT_EQ(n[kNode + "/result"], 1);
  EXPECT_GT(n["/tf"], 50);
  EXPECT_EQ(n[kNode + "/odom"], n["/tf"]);
}

// Cancelling ends the run promptly; its bag is closed and indexed.
TEST_F(Launch, CancelEndsTheRunPromptlyWithAnIndexedBag) {
  clearAll();
  Client& c = client();
  c.sendGoal(shortGoal(60.0), Client::SimpleDoneCallback(), Client::SimpleActiveCallback(), onFeedback);
  ASSERT_TRUE(waitFor([] { return !g_feedback.empty() && g_feedback.back().run_time >= 0.5; }, 600));
  const ros::WallTime t0 = ros::WallTime::now();
  c.cancelGoal();
  ASSERT_TRUE(c.waitForResult(ros::Duration(30)));
  const double took = (ros::WallTime::now() - t0).toSec();
  std::printf("cancel: the goal ended %.2f s after the cancel: %s\n", took, c.getState().getText().c_str());
  EXPECT_LT(took, 5.0);
  EXPECT_EQ(c.getState(), actionlib::SimpleClientGoalState::PREEMPTED);
  const auto res = c.getResult();
  EXPECT_FALSE(res->success);
  EXPECT_EQ(res->result.end_reason, "cancelled");
  rosbag::Bag b;
  EXPECT_NO_THROW(b.open(res->bag, rosbag::bagmode::Read)) << res->bag;
}

// Bad goals are rejected with the parameter named, and the node goes on.
TEST_F(Launch, BadGoalsAreRejectedWithAClearMessage) {
  Client& c = client();
  berm_sim::RunScenarioGoal g;
  g.has_speed_kmh = true;
  g.speed_kmh = 500;
  c.sendGoal(g);
  ASSERT_TRUE(c.waitForResult(ros::Duration(30)));
  EXPECT_EQ(c.getState(), actionlib::SimpleClientGoalState::REJECTED);
  EXPECT_NE(c.getState().getText().find("speed_kmh"), std::string::npos) << c.getState().getText();
  g = berm_sim::RunScenarioGoal();
  g.has_height = true;
  g.height = 0.0;  // 0 is asked (and refused), not "unset"
  c.sendGoal(g);
  ASSERT_TRUE(c.waitForResult(ros::Duration(30)));
  EXPECT_EQ(c.getState(), actionlib::SimpleClientGoalState::REJECTED);
  EXPECT_NE(c.getState().getText().find("height"), std::string::npos) << c.getState().getText();
  g = berm_sim::RunScenarioGoal();
  g.scenario = "S9";
  c.sendGoal(g);
  ASSERT_TRUE(c.waitForResult(ros::Duration(30)));
  EXPECT_EQ(c.getState(), actionlib::SimpleClientGoalState::REJECTED);
}

// While rolling, /joint_states has the wheels' spin and ~odom's pose is the
// base frame's in /tf at the same stamp.
TEST_F(Launch, JointStatesHaveRatesAndOdomMatchesTf) {
  clearAll();
  tf2_ros::Buffer buffer(ros::Duration(60));
  tf2_ros::TransformListener listener(buffer);
  Client& c = client();
  c.sendGoal(shortGoal(0.6));
  ASSERT_TRUE(c.waitForResult(ros::Duration(600)));
  ASSERT_EQ(c.getState(), actionlib::SimpleClientGoalState::SUCCEEDED);
  ros::WallDuration(0.5).sleep();
  std::lock_guard<std::mutex> l(g_mu);
  ASSERT_GT(g_joints.size(), 20u);
  const sensor_msgs::JointState& js = g_joints[g_joints.size() / 2];
  int spinning = 0;
  for (std::size_t i = 0; i < js.name.size(); ++i)
    if (js.name[i].find("_wheel_") != std::string::npos && js.velocity[i] > 0.3) ++spinning;  // 5 km/h / 1.97 m = 0.7 rad/s
  EXPECT_EQ(spinning, 6);
  ASSERT_GT(g_odom.size(), 20u);
  int checked = 0;
  for (std::size_t k = g_odom.size() / 2; k < g_odom.size() && checked < 5; k += 3) {
    const nav_msgs::Odometry& o = g_odom[k];
    geometry_msgs::TransformStamped t;
    try {
      t = buffer.lookupTransform(o.header.frame_id, o.child_frame_id, o.header.stamp);
    } catch (const tf2::TransformException& e) {
      continue;
    }
    ++checked;
    EXPECT_NEAR(t.transform.translation.x, o.pose.pose.position.x, 1e-6);
    EXPECT_NEAR(t.transform.translation.y, o.pose.pose.position.y, 1e-6);
    EXPECT_NEAR(t.transform.translation.z, o.pose.pose.position.z, 1e-6);
    EXPECT_NEAR(std::abs(t.transform.rotation.w * o.pose.pose.orientation.w + t.transform.rotation.x * o.pose.pose.orientation.x +
                         t.transform.rotation.y * o.pose.pose.orientation.y + t.transform.rotation.z * o.pose.pose.orientation.z),
                1.0, 1e-6);
  }
  EXPECT_GE(checked, 3);
}

// Every run's ~berm markers start with a DELETEALL (rviz drops the last
// run's markers).
TEST_F(Launch, BermMarkersStartWithDeleteAll) {
  ros::NodeHandle nh;
  visualization_msgs::MarkerArray got;
  bool have = false;
  ros::Subscriber s = nh.subscribe<visualization_msgs::MarkerArray>(
      kNode + "/berm", 1, [&](const visualization_msgs::MarkerArray::ConstPtr& m) {
        std::lock_guard<std::mutex> l(g_mu);
        got = *m;
        have = true;
      });
  ASSERT_TRUE(waitFor([&] { return have; }, 600));
  std::lock_guard<std::mutex> l(g_mu);
  ASSERT_GE(got.markers.size(), 3u);
  EXPECT_EQ(got.markers[0].action, visualization_msgs::Marker::DELETEALL);
  for (std::size_t i = 1; i < got.markers.size(); ++i) EXPECT_EQ(got.markers[i].action, visualization_msgs::Marker::ADD);
}

// /diagnostics carries the run and the solver, ~status is latched.
TEST_F(Launch, DiagnosticsAndStatusArePublished) {
  ASSERT_TRUE(waitFor([] {
    for (const auto& a : g_diag)
      for (const auto& s : a.status)
        if (s.name.find("solver") != std::string::npos) return true;
    return false;
  }, 60));
  std::lock_guard<std::mutex> l(g_mu);
  std::map<std::string, std::string> keys;
  for (const auto& s : g_diag.back().status)
    for (const auto& kv : s.values) keys[kv.key] = kv.value;
  for (const char* k : {"residual [m/s]", "sweeps used", "real-time factor", "max penetration [m]",
                        "berm generation progress", "state"})
    EXPECT_TRUE(keys.count(k)) << k;
  EXPECT_FALSE(g_status.state.empty());
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_berm_sim_launch");
  ros::AsyncSpinner spinner(2);
  spinner.start();
  return RUN_ALL_TESTS();
}
