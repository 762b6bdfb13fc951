// Helpers the rostests of berm_sim_node share (test/ros/*.test).
#pragma once

#include <ros/ros.h>
#include <std_srvs/Trigger.h>

#include <string>

#include "berm_sim/NodeStatus.h"

namespace berm_sim_test {

/// Spins (wall time) until `done` or the timeout; returns done().
template <class F>
bool spinUntil(F done, double timeout_s, double poll_s = 0.005) {
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(timeout_s);
  while (ros::ok() && ros::WallTime::now() < end) {
    ros::spinOnce();
    if (done()) return true;
    ros::WallDuration(poll_s).sleep();
  }
  return done();
}

/// Calls the std_srvs/Trigger service `node`/`name` (waiting up to 120 s for
/// it); true when the call went through and the node answered success.
inline bool trigger(const std::string& node, const std::string& name, std::string* message = nullptr) {
  std_srvs::Trigger t;
  if (!ros::service::waitForService(node + "/" + name, ros::Duration(120))) return false;
  if (!ros::service::call(node + "/" + name, t)) return false;
  if (message) *message = t.response.message;
  return t.response.success;
}

/// Waits (up to `timeout_s` of wall time) until the node's latched ~status
/// says its run is built (paused, running or done: the berm generated, the
/// truck placed); false on a timeout or an error state.
inline bool waitUntilRunBuilt(const std::string& node, double timeout_s) {
  std::string state;
  ros::NodeHandle nh;
  ros::Subscriber s = nh.subscribe<berm_sim::NodeStatus>(
      node + "/status", 10, [&](const berm_sim::NodeStatus::ConstPtr& m) { state = m->state; });
  return spinUntil([&] { return state == berm_sim::NodeStatus::PAUSED || state == berm_sim::NodeStatus::RUNNING ||
                                state == berm_sim::NodeStatus::DONE; },
                   timeout_s, 0.02);
}

}  // namespace berm_sim_test
