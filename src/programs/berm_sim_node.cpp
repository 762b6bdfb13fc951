// berm_sim_node: the ROS 1 node (sim_node.h). See README.md, "ROS node".
#include <ros/ros.h>

#include <csignal>
#include <cstdio>
#include <exception>

#include "berm_sim/ros/sim_node.h"

namespace {
void onSignal(int) { berm_sim::SimNode::requestShutdown(); }
}  // namespace

int main(int argc, char** argv) {
  // Our own SIGINT/SIGTERM handling: the bag is closed (indexed) first.
  ros::init(argc, argv, "berm_sim_node", ros::init_options::NoSigintHandler);
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  ros::NodeHandle nh, pnh("~");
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
  return status;
}
