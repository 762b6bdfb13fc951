// rostest of berm_sim_node (issues #6, #7, #29), run by test/ros/node_run.test:
// a recorded stretch of the launch's run, the legacy ~run_scenario service
// against the command line, the bags after the node was stopped with
// SIGINT, and `berm_sim render-bag` on the first bag. The tests are
// independent of their order (node_run.test shuffles them): each calls the
// steps it needs (streamed(), scenarioRun(), stopped()), and each step runs
// once, after the steps it depends on.
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>

#include <signal.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "berm_sim/RunScenario.h"
#include "berm_sim/WheelStates.h"
#include "berm_sim/ros/ros_convert.h"
#include "rostest_util.h"

namespace {

const std::string kNode = "/berm_sim_node";
using berm_sim_test::spinUntil;
bool trigger(const std::string& name, std::string* message = nullptr) {
  return berm_sim_test::trigger(kNode, name, message);
}

std::size_t g_wheels = 0;
double g_run_time = 0.0;
void onWheels(const berm_sim::WheelStates::ConstPtr& m) {
  ++g_wheels;
  g_run_time = m->run_time;
}

/// Step 1: the launch's run (S2, 10 km/h, paused at the start) streams for
/// 0.3 s of run time into the first bag. Returns the ~wheel_states received.
std::size_t streamed() {
  static std::size_t received = 0;
  static bool done = false;
  if (done) return received;
  done = true;
  ros::NodeHandle nh;
  static ros::Subscriber s = nh.subscribe(kNode + "/wheel_states", 1000, onWheels);
  EXPECT_TRUE(berm_sim_test::waitUntilRunBuilt(kNode, 300)) << "the node's run was not built";
  spinUntil([] { return s.getNumPublishers() > 0; }, 30);
  EXPECT_TRUE(trigger("unpause"));
  EXPECT_TRUE(spinUntil([] { return g_run_time >= 0.3; }, 300));
  EXPECT_TRUE(trigger("pause"));
  spinUntil([] { return false; }, 0.5);  // drain the queue
  received = g_wheels;
  return received;
}

/// Step 2 (after step 1): ~run_scenario, S1 on a 6 m berm at 5 km/h, which
/// the node records into a bag of its own.
const berm_sim::RunScenario::Response& scenarioRun() {
  static berm_sim::RunScenario rs;
  static bool done = false;
  if (done) return rs.response;
  done = true;
  streamed();
  rs.request.scenario = "S1";
  rs.request.berm = "tri";
  rs.request.height = 2;
  rs.request.length = 6;
  rs.request.speed_kmh = 5;
  rs.request.max_time = 4;
  EXPECT_TRUE(ros::service::call(kNode + "/run_scenario", rs));
  return rs.response;
}

/// Step 3 (after step 2): SIGINT to the node; true once it has exited.
bool stopped() {
  static bool exited = false;
  static bool done = false;
  if (done) return exited;
  done = true;
  scenarioRun();
  ros::NodeHandle nh;
  int pid = 0;
  EXPECT_TRUE(nh.getParam(kNode + "/pid", pid));
  if (pid <= 0 || ::kill(pid, SIGINT) != 0) return false;
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(60);
  while (::kill(pid, 0) == 0 && ros::WallTime::now() < end) ros::WallDuration(0.05).sleep();
  exited = ::kill(pid, 0) != 0;
  return exited;
}

std::string bagParam() {
  ros::NodeHandle pnh("~");
  std::string bag;
  EXPECT_TRUE(pnh.getParam("bag", bag));
  return bag;
}

/// Runs `cmd` and returns its standard output; `status` gets pclose's.
std::string output(const std::string& cmd, int* status) {
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) {
    *status = -1;
    return {};
  }
  std::string out;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  *status = ::pclose(p);
  return out;
}

// ~run_scenario gives the verdict and stopping position of the command
//    line run of the same parameters.
TEST(BermSimNodeRun, RunScenarioMatchesTheCommandLine) {
  const berm_sim::RunScenario::Response& res = scenarioRun();
  ASSERT_TRUE(res.success) << res.message;
  const berm_sim::RunResult& r = res.result;

  const std::string cmd = std::string(BERM_SIM_CLI) +
                          " run --scenario S1 --berm tri --height 2 --length 6 --speed-kmh 5 --max-time 4 --json"
                          " --out /tmp/berm_sim_rostest_cli_" + std::to_string(::getpid()) + " 2>/dev/null";
  int status = 0;
  const std::string out = output(cmd, &status);
  ASSERT_EQ(status, 0) << out;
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

// The bags hold the expected topics and counts and reopen after the node was
// stopped with SIGINT.
TEST(BermSimNodeRun, BagIsWholeAfterSigint) {
  const std::size_t received = streamed();
  ASSERT_TRUE(stopped()) << "the node did not exit on SIGINT";
  const std::string bag = bagParam();
  // The first bag was closed when ~run_scenario started a new run; that run
  // went into a bag of its own, named after its parameters in ~out_dir.
  ros::NodeHandle pnh("~");
  std::string out_dir;
  ASSERT_TRUE(pnh.getParam("out_dir", out_dir));
  for (const std::string& file : {bag, berm_sim::defaultBagName(out_dir, "S1", "tri", 2, 5)}) {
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
      // Everything streamed() received was recorded (decimation 1).
      EXPECT_GE(count[kNode + "/wheel_states"], received);
    } else {
      EXPECT_EQ(count[kNode + "/result"], 1u);  // the ~run_scenario run ended in it
    }
    b.close();
  }
}

// Issue #7, test 4: re-rendering the first bag gives one frame per 1 / fps
// of bag time from its first to its last /tf message (from the first one
// the truck's frames resolve in: after /tf_static).
TEST(BermSimNodeRun, RenderBagGivesTheExpectedFrames) {
  ASSERT_TRUE(stopped()) << "the node did not exit on SIGINT";
  const std::string bag = bagParam();
  double first = -1.0, last = -1.0;
  {
    rosbag::Bag b(bag, rosbag::bagmode::Read);
    // The truck's frame resolves from the first /tf after /tf_static (base_link
    // is on /tf_static); frames start there.
    rosbag::View v(b, rosbag::TopicQuery(std::vector<std::string>{"/tf", "/tf_static"}));
    bool have_static = false;
    for (const rosbag::MessageInstance& m : v) {
      if (m.getTopic() == "/tf_static") have_static = true;
      if (m.getTopic() != "/tf" || !have_static) continue;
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
  int status = 0;
  const std::string text = output(cmd, &status);
  ASSERT_EQ(status, 0) << text;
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
  ros::init(argc, argv, "test_berm_sim_node_run");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
