// berm_sim_node's parameters (private namespace ~) and the requests that
// change them for one run (a RunScenario goal, the legacy service): reading,
// merging and checking, apart from the node itself (sim_node.h).
#pragma once

#include <ros/ros.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "berm_sim/RunScenario.h"
#include "berm_sim/RunScenarioGoal.h"
#include "berm_sim/render/run_frames.h"
#include "berm_sim/ros/ros_convert.h"
#include "berm_sim/study/run_parameters.h"
#include "berm_sim/study/scenario.h"

namespace berm_sim {

/// The node's parameters (private namespace ~), with their defaults: the
/// run parameters' from their table (run_parameters.h, nodeDefault), unset
/// as std::nullopt (the parameters and requests spell it -1 or 0:
/// fromNodeValue).
struct NodeParams {
  std::string scenario = runDefaultText(RunParam::scenario), berm = runDefaultText(RunParam::berm),
              resolution = runDefaultText(RunParam::resolution), load = runDefaultText(RunParam::load);
  double height = nodeDefault(RunParam::height), speed_kmh = nodeDefault(RunParam::speed_kmh);
  std::optional<double> top_width, angle_deg, length;  // unset: the geometry's, the scenario's
  std::string berm_file;
  double max_time = nodeDefault(RunParam::max_time), h = nodeDefault(RunParam::h);
  // Bounds on every run, a goal's or ~run_scenario request's included (docs/security.md):
  double max_sim_time_s = 600.0;  // ~max_time and a request's max_time at most [s]
  int max_particles = 1000000;    // a berm file's count, or a generated berm's estimate, at most
  int iterations = static_cast<int>(nodeDefault(RunParam::iterations));
  double active_set = nodeDefault(RunParam::active_set);
  int threads = static_cast<int>(nodeDefault(RunParam::threads));
  std::uint64_t seed = static_cast<std::uint64_t>(nodeDefault(RunParam::seed));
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
/// Checks the parameters a run is built from (the run parameters by their
/// table's checks); the message names the parameter (std::invalid_argument).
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
