// berm_sim_node: the roscpp adapter over ScenarioRun (scenario.h). It reads
// commands, steps the run, and publishes; no physics lives here. Every
// topic, service, action and parameter: docs/ros-node-api.md.
//
// Threads (docs/ros-node-api.md, "Threads"):
//  - the main thread (spin()) builds runs (the berm generation, the truck's
//    settling), steps them and publishes; it alone writes the bag;
//  - one ros::AsyncSpinner thread serves the global callback queue: ~pause,
//    ~unpause, ~step, ~reset, ~truck_cmd, the ~run_scenario action's goals
//    and cancels, the /diagnostics and ~status timer (and /clock);
//  - one more spinner thread serves the legacy ~run_scenario service alone
//    (it blocks until its run ends).
// run_mu_ guards the run (run_, the bag, the trackers); a step holds it, so
// ~step and ~truck_cmd land between two steps. req_mu_ guards the run
// requests and the goal. The state (NodeStatus) is atomic.
//
// Time: /clock is the simulated time. It starts at 1 s (so that no message
// is stamped at or before ros::TIME_MIN, which rosbag refuses) and never goes
// backwards: every new run (~reset, a goal) restarts the scenario at its own
// t = 0 while /clock goes on from where it was. ~wheel_states carries the
// scenario's own time (run_time) beside the stamp.
#pragma once

#include <actionlib/server/action_server.h>
#include <diagnostic_updater/diagnostic_updater.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <rosbag/bag.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_broadcaster.h>

#include <atomic>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "berm_sim/NodeStatus.h"
#include "berm_sim/RunResult.h"
#include "berm_sim/RunScenario.h"
#include "berm_sim/RunScenarioAction.h"
#include "berm_sim/Step.h"
#include "berm_sim/TruckCmd.h"
#include "berm_sim/render/run_frames.h"
#include "berm_sim/ros/node_params.h"
#include "berm_sim/ros/ros_convert.h"
#include <image_transport/image_transport.h>
#include "berm_sim/study/scenario.h"
#include "std_srvs/Trigger.h"

namespace berm_sim {

using RunScenarioServer = actionlib::ActionServer<berm_sim::RunScenarioAction>;
using RunGoalHandle = RunScenarioServer::GoalHandle;

/// A run to start (the launch's, ~reset's, a goal's, ~run_scenario's).
struct RunRequest {
  NodeParams p;
  std::string origin;          // "launch", "reset", "goal", "service"
  bool reuse_berm = false;     // ~reset: the current run's berm
  std::string bag;             // the bag to record into ("": none)
  std::uint64_t ticket = 0;    // ~run_scenario waits for this ticket to end
  bool has_goal = false;
  RunGoalHandle goal;
};

/// How the run of a request ended (for its goal or service caller).
struct RunOutcome {
  std::uint64_t ticket = 0;
  bool success = false;
  bool cancelled = false;
  std::string message, bag;
  berm_sim::RunResult result;
};

class SimNode {
 public:
  /// Reads the parameters (a bad one: std::invalid_argument naming it) and
  /// queues the first run; spin() builds it.
  SimNode(ros::NodeHandle& nh, ros::NodeHandle& pnh);
  ~SimNode();

  /// Builds runs, steps and publishes until ros::ok() turns false, a signal
  /// (requestShutdown) or, with exit_when_done, the end of the launch's run.
  /// Closes (indexes) the bag on every way out.
  void spin();
  /// Async-signal-safe: makes spin() return, also during a berm generation
  /// (SIGINT, SIGTERM handlers).
  static void requestShutdown();

 private:
  // --- the main thread ---
  bool keepGoing() const;
  void startRequested(RunRequest req);
  ScenarioSpec prepareBerm(const RunRequest& req);
  void installRun(const RunRequest& req, std::unique_ptr<ScenarioRun> run);
  void failRequest(const RunRequest& req, const std::string& what, bool cancelled);
  bool stepOnce();   // one step and the publications due; false once the run ended (run_mu_ held)
  void endRun(const std::string& reason);  // run_mu_ held; reason "" = the run's own end
  void finishJob(RunOutcome out);
  void publishAll(bool force);
  void publishClock();
  void onClockTimer(const ros::WallTimerEvent&);
  void publishCamera(const Image& img, const Camera& cam);
  void publishTf();
  void publishWheels();
  void publishStats();
  void publishParticles();
  void publishBerm();
  void publishFeedback();
  void openBag(const std::string& file);
  void closeBag();
  template <class M>
  void record(const std::string& topic, const M& msg);
  ros::Time now() const;
  std::string bagFor(const NodeParams& p, const std::string& asked);

  // --- status and diagnostics (any thread) ---
  void setState(const std::string& state, const std::string& message = "", double progress = 0.0);
  void publishStatus();
  void onDiagTimer(const ros::WallTimerEvent&);
  void diagRun(diagnostic_updater::DiagnosticStatusWrapper& s);
  void diagSolver(diagnostic_updater::DiagnosticStatusWrapper& s);
  void onBermProgress(const FillProgress& fp);
  bool busy(std::string& why) const;

  // --- callbacks (spinner threads) ---
  bool onPause(std_srvs::Trigger::Request&, std_srvs::Trigger::Response&);
  bool onUnpause(std_srvs::Trigger::Request&, std_srvs::Trigger::Response&);
  bool onReset(std_srvs::Trigger::Request&, std_srvs::Trigger::Response&);
  bool onStep(berm_sim::Step::Request&, berm_sim::Step::Response&);
  bool onRunScenario(berm_sim::RunScenario::Request&, berm_sim::RunScenario::Response&);
  void onTruckCmd(const berm_sim::TruckCmd::ConstPtr& msg);
  void onGoal(RunGoalHandle gh);
  void onCancel(RunGoalHandle gh);
  std::uint64_t submit(RunRequest req);
  RunOutcome waitFor(std::uint64_t ticket);

  static std::atomic<bool> shutdown_requested_;
  ros::NodeHandle nh_, pnh_, svc_nh_;
  ros::CallbackQueue svc_queue_;
  std::unique_ptr<ros::AsyncSpinner> spinner_, svc_spinner_;
  NodeParams p_;      // the launch's parameters
  NodeParams run_p_;  // the current run's

  // The run (run_mu_).
  std::mutex run_mu_;
  ScenarioSpec spec_;
  std::unique_ptr<ScenarioRun> run_;
  RunRequest cur_;               // the request of the current run
  std::string cached_berm_;      // the current run's generated berm (in out_dir), for ~reset
  bool ended_ = true;
  std::uint64_t started_ticket_ = 0;  // the last request installed (start_ok_) or failed
  bool start_ok_ = false;
  double clock_offset_ = 1.0;    // /clock = offset + run time
  double next_output_ = 0.0, next_particles_ = 0.0, next_feedback_ = 0.0;
  double drive_torque_ = 0.0;
  WheelTrackers trackers_;
  berm_sim::RunResult last_result_;
  int particle_clouds_ = 0, runs_started_ = 0;
  ros::WallTime wall_start_;
  double sim_at_wall_start_ = 0.0;
  std::unique_ptr<rosbag::Bag> bag_;
  std::string bag_file_;
  std::set<std::string> bags_written_;
  bool bag_static_pending_ = false;
  std::unique_ptr<FrameRecorder> recorder_;

  // Requests (req_mu_).
  std::mutex req_mu_;
  std::condition_variable req_cv_, done_cv_;
  std::unique_ptr<RunRequest> pending_;
  bool goal_active_ = false;     // a goal or a ~run_scenario call owns the current or pending run
  RunGoalHandle active_goal_;
  std::uint64_t next_ticket_ = 1;
  std::vector<RunOutcome> outcomes_;  // of the ~run_scenario calls still waiting
  std::atomic<bool> abort_run_{false};  // end the current run or generation (cancel, superseded)
  std::string abort_reason_;            // req_mu_
  std::atomic<bool> paused_{false};

  // Status and diagnostics (stat_mu_).
  mutable std::mutex stat_mu_;
  berm_sim::NodeStatus status_;
  berm_sim::SolverReport last_stats_;
  double gen_progress_ = 0.0;
  std::string gen_phase_;
  std::string last_error_;
  bool blow_up_ = false;
  int diag_sweeps_cap_ = 100;    // the run's iterations
  double diag_tolerance_ = 1e-4; // the run's solver tolerance [m/s]
  ros::WallTime next_gen_report_;

  ros::Publisher clock_pub_, joint_pub_, odom_pub_, wheels_pub_, particles_pub_, berm_pub_, stats_pub_, result_pub_,
      status_pub_;
  ros::ServiceServer pause_srv_, unpause_srv_, reset_srv_, step_srv_, run_srv_;
  ros::Subscriber cmd_sub_;
  ros::WallTimer diag_timer_, clock_timer_;
  std::mutex clock_mu_;          // /clock never goes backwards: one publisher at a time
  double clock_now_ = 1.0;       // the last /clock [s]
  ros::WallTime last_clock_wall_;
  std::unique_ptr<diagnostic_updater::Updater> diag_;
  std::unique_ptr<RunScenarioServer> action_;
  std::unique_ptr<tf2_ros::TransformBroadcaster> tf_;
  std::unique_ptr<tf2_ros::StaticTransformBroadcaster> tf_static_;
  std::unique_ptr<image_transport::ImageTransport> it_;
  image_transport::CameraPublisher camera_pub_;
};

}  // namespace berm_sim
