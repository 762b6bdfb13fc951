// berm_sim_node: the ROS 1 node (sim_node.h). See docs/ros-node-api.md.
#include <ros/ros.h>

#include <csignal>
#include <cstdio>
#include <exception>

#include "berm_sim/ros/sim_node.h"

namespace {
void onSignal(int) { berm_sim::SimNode::requestShutdown(); }
}  // namespace

int main(int argc, char** argv) {
  // Our own SIGINT/SIGTERM handling: the run ends and the bag is closed
  // (indexed) first, at any moment (also during the berm generation).
  ros::init(argc, argv, "berm_sim_node", ros::init_options::NoSigintHandler);
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  // The simulation owns the time: /use_sim_time true unless someone set it
  // (before the first NodeHandle: ros::start() reads it).
  if (ros::master::check() && !ros::param::has("/use_sim_time")) ros::param::set("/use_sim_time", true);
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
