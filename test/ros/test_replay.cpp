// rostest of launch/replay.launch (issue #29, run by test/ros/replay.test):
// the bag that scenario.launch recorded (exit_when_done: the node ends by
// itself, exit status 0) plays with /clock; /tf from the bag alone, or with
// robot_state_publisher:=true the links from robot_state_publisher and only
// the truck's root transform from the bag: never two sources for a frame.
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <sensor_msgs/JointState.h>
#include <tf2_msgs/TFMessage.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <map>
#include <mutex>
#include <set>
#include <string>

namespace {

std::mutex g_mu;
std::map<std::string, std::set<std::string>> g_sources;  // child frame -> publishers
int g_joint_states = 0;

void onTf(const ros::MessageEvent<tf2_msgs::TFMessage const>& ev) {
  std::lock_guard<std::mutex> l(g_mu);
  for (const auto& t : ev.getMessage()->transforms) g_sources[t.child_frame_id].insert(ev.getPublisherName());
}
void onJoints(const sensor_msgs::JointState::ConstPtr&) {
  std::lock_guard<std::mutex> l(g_mu);
  ++g_joint_states;
}

/// Waits (wall time) for the recording node to end, by its pid.
bool recorderEnded(double timeout_s) {
  ros::NodeHandle nh;
  int pid = 0;
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(timeout_s);
  while (ros::WallTime::now() < end && !nh.getParam("/berm_sim_node/pid", pid)) ros::WallDuration(0.1).sleep();
  if (pid == 0) return false;
  while (ros::WallTime::now() < end && ::kill(pid, 0) == 0) ros::WallDuration(0.1).sleep();
  return ::kill(pid, 0) != 0;
}

pid_t launchReplay(const std::string& bag, bool rsp) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::setpgid(0, 0);
    const std::string b = "bag:=" + bag, r = std::string("robot_state_publisher:=") + (rsp ? "true" : "false");
    ::execlp("roslaunch", "roslaunch", "berm_sim", "replay.launch", b.c_str(), r.c_str(), "loop:=true", "rate:=0.5",
             static_cast<char*>(nullptr));
    ::_exit(127);
  }
  return pid;
}

void stopReplay(pid_t pid) {
  ::kill(-pid, SIGINT);
  int status = 0;
  for (int i = 0; i < 300 && ::waitpid(pid, &status, WNOHANG) == 0; ++i) ros::WallDuration(0.05).sleep();
  ::kill(-pid, SIGKILL);
  ::waitpid(pid, &status, WNOHANG);
}

void playAndCheck(bool rsp) {
  ros::NodeHandle nh, pnh("~");
  std::string bag;
  ASSERT_TRUE(pnh.getParam("bag", bag));
  {
    std::lock_guard<std::mutex> l(g_mu);
    g_sources.clear();
    g_joint_states = 0;
  }
  ros::Subscriber s1 = nh.subscribe("/tf", 1000, onTf);
  ros::Subscriber s2 = nh.subscribe("/joint_states", 1000, onJoints);
  const pid_t pid = launchReplay(bag, rsp);
  ASSERT_GT(pid, 0);
  tf2_ros::Buffer buffer;
  tf2_ros::TransformListener listener(buffer);
  bool resolved = false;
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(120);
  while (ros::WallTime::now() < end && !resolved) {
    resolved = buffer.canTransform("world", "tyre_front_left", ros::Time(0)) &&
               buffer.canTransform("world", "base_link", ros::Time(0));
    ros::WallDuration(0.1).sleep();
  }
  ros::WallDuration(3.0).sleep();  // a few loops of the bag
  stopReplay(pid);
  EXPECT_TRUE(resolved) << "tf: world -> tyre_front_left / base_link";
  std::lock_guard<std::mutex> l(g_mu);
  EXPECT_GT(g_joint_states, 0);
  ASSERT_TRUE(g_sources.count("chassis"));
  ASSERT_TRUE(g_sources.count("hub_front_left"));  // (tyre_*: fixed joints, /tf_static with robot_state_publisher)
  for (const auto& f : g_sources) EXPECT_EQ(f.second.size(), 1u) << f.first << " has " << f.second.size() << " sources";
  if (rsp) {
    EXPECT_EQ(*g_sources["chassis"].begin(), "/tf_root_relay");
    EXPECT_EQ(*g_sources["hub_front_left"].begin(), "/robot_state_publisher");
  } else {
    EXPECT_EQ(*g_sources["hub_front_left"].begin(), "/player");
  }
}

TEST(Replay, TheRecordingNodeEndedByItself) { EXPECT_TRUE(recorderEnded(900)); }

TEST(Replay, BagTfAloneHasOneSourcePerFrame) {
  ASSERT_TRUE(recorderEnded(900));
  playAndCheck(false);
}

TEST(Replay, RobotStatePublisherFedConsistently) {
  ASSERT_TRUE(recorderEnded(900));
  playAndCheck(true);
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_berm_sim_replay");
  ros::AsyncSpinner spinner(2);
  spinner.start();
  return RUN_ALL_TESTS();
}
