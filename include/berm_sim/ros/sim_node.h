// berm_sim_node: the roscpp adapter over ScenarioRun (scenario.h). It reads
// its parameters, steps the run, and publishes; no physics lives here.
// Every topic, service and parameter is listed in README.md, "ROS node".
//
// Time: /clock is the simulated time. It starts at 1 s (so that no message
// is stamped at or before ros::TIME_MIN, which rosbag refuses) and never goes
// backwards: after ~reset the scenario restarts at its own t = 0 while /clock
// goes on from where it was. ~wheel_states carries the scenario's own time
// (run_time) beside the stamp.
#pragma once

#include <ros/ros.h>
#include <rosbag/bag.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_broadcaster.h>

#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include "berm_sim/RunResult.h"
#include "berm_sim/RunScenario.h"
#include "berm_sim/Step.h"
#include "berm_sim/TruckCmd.h"
#include "berm_sim/render/run_frames.h"
#include "berm_sim/ros/ros_convert.h"
#include <image_transport/image_transport.h>
#include "berm_sim/study/scenario.h"
#include "std_srvs/Trigger.h"

namespace berm_sim {

/// The node's parameters (private namespace ~), with their defaults.
struct NodeParams {
  std::string scenario = "S2", berm = "tri", resolution = "coarse", load = "loaded";
  double height = 2.0, top_width = -1.0, speed_kmh = 30.0, angle_deg = -1.0, length = 0.0;
  std::string berm_file;
  double max_time = 20.0, h = 1e-3;
  // Bounds on every run, a ~run_scenario request's included (docs/security.md):
  double max_sim_time_s = 600.0;  // ~max_time and a request's max_time at most [s]
  int max_particles = 1000000;    // a berm file's count, or a generated berm's estimate, at most
  int iterations = 100, threads = 1;
  std::uint64_t seed = 1;
  double output_rate = 100.0;    // /tf, /joint_states, ~wheel_states, ~solver_stats [Hz of sim time]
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
};

class SimNode {
 public:
  /// Reads the parameters (a bad one: std::invalid_argument naming it), loads
  /// robot_description when it is not set, builds the first run.
  SimNode(ros::NodeHandle& nh, ros::NodeHandle& pnh);
  ~SimNode();

  /// Steps and publishes until ros::ok() turns false (or the run is done
  /// with exit_when_done). Services are served in between steps.
  void spin();
  /// Closes the bag (if recording), indexing it.
  void closeBag();
  /// Async-signal-safe: makes spin() return (SIGINT, SIGTERM handlers).
  static void requestShutdown();

 private:
  void readParams();
  ScenarioSpec specFrom(const NodeParams& p) const;
  void startRun(const ScenarioSpec& spec);
  bool stepOnce();   // one step and the publications due; false once the run ended
  void publishAll(bool force);
  void publishClock();
  void publishCamera(const Image& img, const Camera& cam);
  void publishTf();
  void publishWheels();
  void publishStats();
  void publishParticles();
  void publishBerm();
  void endRun();
  void openBag(const std::string& file);
  template <class M>
  void record(const std::string& topic, const M& msg);
  ros::Time now() const;

  bool onPause(std_srvs::Trigger::Request&, std_srvs::Trigger::Response&);
  bool onUnpause(std_srvs::Trigger::Request&, std_srvs::Trigger::Response&);
  bool onReset(std_srvs::Trigger::Request&, std_srvs::Trigger::Response&);
  bool onStep(berm_sim::Step::Request&, berm_sim::Step::Response&);
  bool onRunScenario(berm_sim::RunScenario::Request&, berm_sim::RunScenario::Response&);
  void onTruckCmd(const berm_sim::TruckCmd::ConstPtr& msg);

  static std::atomic<bool> shutdown_requested_;
  ros::NodeHandle nh_, pnh_;
  NodeParams p_;
  ScenarioSpec spec_;
  std::unique_ptr<ScenarioRun> run_;
  std::string cached_berm_;   // the generated berm (in out_dir), for ~reset
  bool paused_ = false, ended_ = false;
  double clock_offset_ = 1.0;  // /clock = offset + run time
  double next_output_ = 0.0, next_particles_ = 0.0;
  double next_progress_ = 0.0;  // simulated time of the next progress line [s]
  double drive_torque_ = 0.0;
  WheelTrackers trackers_;
  berm_sim::RunResult last_result_;
  int particle_clouds_ = 0, runs_started_ = 0;
  ros::WallTime wall_start_;
  double sim_at_wall_start_ = 0.0;

  ros::Publisher clock_pub_, joint_pub_, wheels_pub_, particles_pub_, berm_pub_, stats_pub_, result_pub_;
  ros::ServiceServer pause_srv_, unpause_srv_, reset_srv_, step_srv_, run_srv_;
  ros::Subscriber cmd_sub_;
  std::unique_ptr<tf2_ros::TransformBroadcaster> tf_;
  std::unique_ptr<tf2_ros::StaticTransformBroadcaster> tf_static_;
  std::unique_ptr<rosbag::Bag> bag_;
  std::unique_ptr<image_transport::ImageTransport> it_;
  image_transport::CameraPublisher camera_pub_;
  std::unique_ptr<FrameRecorder> recorder_;
  std::string bag_file_;
  bool bag_static_pending_ = false;
};

}  // namespace berm_sim
