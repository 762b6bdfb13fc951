// berm_sim_node's parameters (private namespace ~) and the requests that
// change them for one run (a RunScenario goal, the legacy service): reading,
// merging and checking, apart from the node itself (sim_node.h).
#pragma once

#include <ros/ros.h>

#include <cstdint>
#include <string>
#include <vector>

#include "berm_sim/RunScenario.h"
#include "berm_sim/RunScenarioGoal.h"
#include "berm_sim/render/run_frames.h"
#include "berm_sim/ros/ros_convert.h"
#include "berm_sim/study/scenario.h"

namespace berm_sim {

/// The node's parameters (private namespace ~), with their defaults.
struct NodeParams {
  std::string scenario = "S2", berm = "tri", resolution = "coarse", load = "loaded";
  double height = 2.0, top_width = -1.0, speed_kmh = 30.0, angle_deg = -1.0, length = 0.0;
  std::string berm_file;
  double max_time = 20.0, h = 1e-3;
  // Bounds on every run, a goal's or ~run_scenario request's included (docs/security.md):
  double max_sim_time_s = 600.0;  // ~max_time and a request's max_time at most [s]
  int max_particles = 1000000;    // a berm file's count, or a generated berm's estimate, at most
  int iterations = 100, threads = 1;
  std::uint64_t seed = 1;
  double output_rate = 100.0;    // /tf, /joint_states, ~odom, ~wheel_states, ~solver_stats [Hz of sim time]
  double particles_rate = 5.0;   // ~particles [Hz of sim time], only while subscribed
  bool real_time = false;        // throttle to real time
  bool autostart = true;         // start stepping at once (else paused)
  bool exit_when_done = false;   // shut down after the run ends (roslaunch demo)
  bool record = false;
  std::string bag;               // default <out_dir>/<scenario>_<berm>_H<h>_<v>kmh.bag
  std::string out_dir = "runs";  // relative paths: to the node's working folder (roslaunch: ~/.ros)
  std::vector<std::string> record_topics;  // empty: all the node publishes
  int record_particle_decimation = 10;     // record every N-th particle cloud
  bool render = false;           // render frames (out_dir/<run>_frames/) and publish ~camera/image
  std::string camera = "oblique";
  double render_fps = 10.0;      // frames per simulated second
  int render_width = 960, render_height = 540;
  FrameNames frames;             // world_frame, odom_frame, base_frame (a URDF link)
  double diagnostic_period = 1.0;  // /diagnostics and ~status refresh [s of wall time]
};

/// Reads every parameter from `pnh` (absent: the default). Throws
/// std::invalid_argument naming a parameter of the wrong kind (~seed < 0).
NodeParams readNodeParams(const ros::NodeHandle& pnh);
/// Checks the parameters a run is built from; the message names the
/// parameter (std::invalid_argument).
void validateNodeParams(const NodeParams& p);
/// `base` with the goal's set fields (docs/ros.md: each field has an
/// explicit "unset"); checked (std::invalid_argument naming the field), the
/// bounds too (checkParticles), so that a refused goal never ends the
/// current run.
NodeParams mergeGoal(const NodeParams& base, const berm_sim::RunScenarioGoal& g);
/// The legacy ~run_scenario service: empty strings and zeros keep `base`;
/// checked as mergeGoal.
NodeParams mergeServiceRequest(const NodeParams& base, const berm_sim::RunScenario::Request& r);
/// The scenario spec of a run.
ScenarioSpec specFromParams(const NodeParams& p);
/// The run's particles within ~max_particles: a berm file's count (from its
/// header), or the estimate of the berm to generate (before generating it);
/// std::invalid_argument otherwise.
void checkParticles(const NodeParams& p, const ScenarioSpec& s);
/// The renderer's options from the node's parameters.
RunRenderOptions renderOptions(const NodeParams& p);
/// "S2 tri H 2 m 10 km/h coarse" (~status).
std::string runLabel(const NodeParams& p);

}  // namespace berm_sim
