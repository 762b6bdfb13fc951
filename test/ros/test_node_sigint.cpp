// rostest (issue #30 failure 3, run by test/ros/sigint.test): a SIGINT while
// berm_sim_node generates its berm ends the node within a few seconds, and
// the bag it had opened is closed and indexed (rosbag opens it, `rosbag
// info` reads it). Before the fix the signal was ignored until roslaunch
// escalated to SIGKILL, leaving the bag unindexed.
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>

#include <signal.h>

#include <cstdio>
#include <string>

#include "berm_sim/NodeStatus.h"
#include "berm_sim/Step.h"
#include "rostest_util.h"

namespace {

const std::string kNode = "/berm_sim_node";
berm_sim::NodeStatus g_status;
int g_statuses = 0;

void onStatus(const berm_sim::NodeStatus::ConstPtr& m) {
  g_status = *m;
  ++g_statuses;
}

using berm_sim_test::spinUntil;

TEST(BermSimNodeSigint, SigintDuringBermGenerationEndsTheNodeWithAnIndexedBag) {
  ros::NodeHandle nh, pnh("~");
  ros::Subscriber s = nh.subscribe(kNode + "/status", 10, onStatus);
  ASSERT_TRUE(spinUntil([] { return g_statuses > 0 && g_status.state == berm_sim::NodeStatus::GENERATING_BERM; }, 120))
      << "state " << g_status.state;
  // The services answer during the generation (busy, or at once).
  berm_sim::Step st;
  st.request.steps = 1;
  ASSERT_TRUE(ros::service::call(kNode + "/step", st));
  EXPECT_FALSE(st.response.success);
  EXPECT_NE(st.response.message.find("busy: generating the berm"), std::string::npos) << st.response.message;
  ros::WallDuration(1.0).sleep();  // well inside the generation
  int pid = 0;
  ASSERT_TRUE(nh.getParam(kNode + "/pid", pid));
  std::string bag;
  ASSERT_TRUE(pnh.getParam("bag", bag));
  const ros::WallTime t0 = ros::WallTime::now();
  ASSERT_EQ(::kill(pid, SIGINT), 0);
  while (::kill(pid, 0) == 0 && (ros::WallTime::now() - t0).toSec() < 30) ros::WallDuration(0.02).sleep();
  const double took = (ros::WallTime::now() - t0).toSec();
  std::printf("the node ended %.2f s after SIGINT during the berm generation\n", took);
  ASSERT_NE(::kill(pid, 0), 0) << "the node did not exit on SIGINT";
  EXPECT_LT(took, 5.0);

  rosbag::Bag b;
  ASSERT_NO_THROW(b.open(bag, rosbag::bagmode::Read)) << "not an indexed bag: " << bag;
  b.close();
  const std::string cmd = "rosbag info " + bag + " >/dev/null 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_berm_sim_node_sigint");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
