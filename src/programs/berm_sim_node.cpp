// berm_sim_node: the ROS 1 node (sim_node.h). See docs/ros.md.
#include <ros/ros.h>

#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <exception>
#include <fstream>
#include <iterator>
#include <string>

#include "berm_sim/ros/sim_node.h"
#include "omp_wait_policy.h"

namespace {
void onSignal(int) { berm_sim::SimNode::requestShutdown(); }

/// True if this process was started by roslaunch (its parent's command line
/// names it).
bool startedByRoslaunch() {
  std::ifstream in("/proc/" + std::to_string(getppid()) + "/cmdline", std::ios::binary);
  const std::string cmd((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return cmd.find("roslaunch") != std::string::npos;
}
}  // namespace

int main(int argc, char** argv) {
  berm_sim::passiveOmpWait(argv);  // may re-exec: first
  // Our own SIGINT/SIGTERM handling: the run ends and the bag is closed
  // (indexed) first, at any moment (also during the berm generation).
  ros::init(argc, argv, "berm_sim_node", ros::init_options::NoSigintHandler);
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  // The simulation owns the time: /use_sim_time true unless someone set it
  // (before the first NodeHandle: ros::start() reads it).
  if (ros::master::check() && !ros::param::has("/use_sim_time")) ros::param::set("/use_sim_time", true);
  ros::NodeHandle nh, pnh("~");
  bool exit_when_done = false;
  pnh.param("exit_when_done", exit_when_done, false);
  int status = 0;
  try {
    berm_sim::SimNode node(nh, pnh);
    node.spin();
  } catch (const std::exception& e) {
    ROS_FATAL("berm_sim_node: %s", e.what());
    std::fprintf(stderr, "berm_sim_node: %s\n", e.what());
    status = 2;
  }
  ros::shutdown();
  // With exit_when_done the launch ends with the run. The node is not
  // `required` (a required node's clean exit prints roslaunch's red "REQUIRED
  // process has died!"), and a roslaunch that started its own master keeps
  // running while the master and rosout do; so, after a clean end, the node
  // asks its roslaunch to shut down, as Ctrl-C would: a child process waits
  // until roslaunch has seen this process end cleanly (reaped it), then
  // sends roslaunch SIGINT.
  if (status == 0 && exit_when_done && startedByRoslaunch()) {
    const pid_t launch = getppid(), self = getpid();
    if (fork() == 0) {
      for (int i = 0; i < 1200 && kill(self, 0) == 0; ++i) usleep(50000);  // at most 60 s
      usleep(300000);  // roslaunch polls its processes every 0.1 s
      kill(launch, SIGINT);
      _exit(0);
    }
  }
  return status;
}
