#include "berm_sim/ros/sim_node.h"

#include <boost/bind/bind.hpp>
#include <geometry_msgs/TransformStamped.h>
#include <rosgraph_msgs/Clock.h>
#include <sensor_msgs/JointState.h>
#include <sensor_msgs/PointCloud2.h>
#include <tf2_msgs/TFMessage.h>
#include <visualization_msgs/MarkerArray.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <unistd.h>
#include <stdexcept>

#include "berm_sim/SolverReport.h"
#include "berm_sim/WheelStates.h"
#include "berm_sim/assets/output_files.h"
#include "berm_sim/core/world.h"
#include "berm_sim/study/fill_progress.h"
#include "berm_sim/study/truck.h"
#include "berm_sim/study/truck_scene.h"

namespace berm_sim {

namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument(what);
}

/// Thrown from the berm generation's progress callback to end it early.
struct RunAborted : std::runtime_error {
  using std::runtime_error::runtime_error;
};

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

}  // namespace

std::atomic<bool> SimNode::shutdown_requested_{false};

void SimNode::requestShutdown() { shutdown_requested_ = true; }

SimNode::SimNode(ros::NodeHandle& nh, ros::NodeHandle& pnh) : nh_(nh), pnh_(pnh), svc_nh_(pnh) {
  p_ = readNodeParams(pnh_);
  validateNodeParams(p_);
  {
    // ~base_frame names a link of the node's truck (the default truck.yaml's URDF): checked now, not
    // after a berm generation.
    const RobotModel truck = loadUrdf(loadTruckConfig(defaultTruckConfigFile()).urdf_file);
    require(truck.findLink(p_.frames.base) != nullptr,
            "~base_frame must name a link of the truck's URDF (base_link, chassis, ...), got '" + p_.frames.base + "'");
  }
  svc_nh_.setCallbackQueue(&svc_queue_);
  clock_pub_ = nh_.advertise<rosgraph_msgs::Clock>("/clock", 10);
  joint_pub_ = nh_.advertise<sensor_msgs::JointState>("joint_states", 10);
  odom_pub_ = pnh_.advertise<nav_msgs::Odometry>("odom", 10);
  wheels_pub_ = pnh_.advertise<berm_sim::WheelStates>("wheel_states", 10);
  particles_pub_ = pnh_.advertise<sensor_msgs::PointCloud2>("particles", 2);
  berm_pub_ = pnh_.advertise<visualization_msgs::MarkerArray>("berm", 1, true);
  stats_pub_ = pnh_.advertise<berm_sim::SolverReport>("solver_stats", 10);
  result_pub_ = pnh_.advertise<berm_sim::RunResult>("result", 1, true);
  status_pub_ = pnh_.advertise<berm_sim::NodeStatus>("status", 1, true);
  pause_srv_ = pnh_.advertiseService("pause", &SimNode::onPause, this);
  unpause_srv_ = pnh_.advertiseService("unpause", &SimNode::onUnpause, this);
  reset_srv_ = pnh_.advertiseService("reset", &SimNode::onReset, this);
  step_srv_ = pnh_.advertiseService("step", &SimNode::onStep, this);
  run_srv_ = svc_nh_.advertiseService("run_scenario", &SimNode::onRunScenario, this);
  cmd_sub_ = pnh_.subscribe("truck_cmd", 10, &SimNode::onTruckCmd, this);
  tf_ = std::make_unique<tf2_ros::TransformBroadcaster>();
  tf_static_ = std::make_unique<tf2_ros::StaticTransformBroadcaster>();
  it_ = std::make_unique<image_transport::ImageTransport>(pnh_);
  camera_pub_ = it_->advertiseCamera("camera/image", 2);
  diag_ = std::make_unique<diagnostic_updater::Updater>(nh_, pnh_);
  diag_->setHardwareID("berm_sim");
  diag_->add("run", this, &SimNode::diagRun);
  diag_->add("solver", this, &SimNode::diagSolver);
  action_ = std::make_unique<RunScenarioServer>(pnh_, "run_scenario", boost::bind(&SimNode::onGoal, this, boost::placeholders::_1),
                                                boost::bind(&SimNode::onCancel, this, boost::placeholders::_1), false);
  paused_ = !p_.autostart;
  status_.state = berm_sim::NodeStatus::IDLE;
  publishStatus();

  RunRequest first;
  first.p = p_;
  first.origin = "launch";
  first.bag = p_.record ? bagFor(p_, p_.bag) : "";
  pending_ = std::make_unique<RunRequest>(first);
  pnh_.setParam("pid", static_cast<int>(::getpid()));
}

SimNode::~SimNode() {
  if (spinner_) spinner_->stop();
  if (svc_spinner_) svc_spinner_->stop();
  closeBag();
  if (!cached_berm_.empty()) std::remove(cached_berm_.c_str());
}

// ------------------------------------------------------------ main loop ----

bool SimNode::keepGoing() const { return ros::ok() && !shutdown_requested_; }

void SimNode::spin() {
  action_->start();
  diag_timer_ = nh_.createWallTimer(ros::WallDuration(p_.diagnostic_period), &SimNode::onDiagTimer, this);
  clock_timer_ = nh_.createWallTimer(ros::WallDuration(0.2), &SimNode::onClockTimer, this);
  spinner_ = std::make_unique<ros::AsyncSpinner>(1);
  svc_spinner_ = std::make_unique<ros::AsyncSpinner>(1, &svc_queue_);
  spinner_->start();
  svc_spinner_->start();
  while (keepGoing()) {
    std::unique_ptr<RunRequest> req;
    {
      std::unique_lock<std::mutex> lk(req_mu_);
      req = std::move(pending_);
    }
    if (req) {
      startRequested(std::move(*req));
      continue;
    }
    std::unique_lock<std::mutex> lk(run_mu_);
    if (p_.exit_when_done && ended_ && cur_.origin == "launch" && !goal_active_) break;
    if (paused_ || ended_ || !run_) {
      lk.unlock();
      ros::WallDuration(0.01).sleep();
      continue;
    }
    if (abort_run_) {
      std::string why;
      {
        std::lock_guard<std::mutex> rl(req_mu_);
        why = abort_reason_;
      }
      endRun(why.empty() ? "cancelled" : why);
      continue;
    }
    try {
      stepOnce();
    } catch (const std::exception& e) {
      ROS_ERROR("berm_sim_node: the run failed: %s", e.what());
      {
        std::lock_guard<std::mutex> sl(stat_mu_);
        blow_up_ = true;
        last_error_ = e.what();
      }
      endRun(std::string("error: ") + e.what());
    }
    lk.unlock();
    if (p_.real_time && run_) {
      const double ahead = (run_->time() - sim_at_wall_start_) - (ros::WallTime::now() - wall_start_).toSec();
      if (ahead > 0.0) ros::WallDuration(std::min(ahead, 0.1)).sleep();
    }
  }
  setState(berm_sim::NodeStatus::SHUTTING_DOWN, shutdown_requested_ ? "signal" : "done");
  {
    std::lock_guard<std::mutex> lk(run_mu_);
    if (run_ && !ended_) endRun("the node is shutting down");
    closeBag();
  }
  std::unique_ptr<RunRequest> left;
  {
    std::lock_guard<std::mutex> rl(req_mu_);
    left = std::move(pending_);
  }
  if (left) {
    std::lock_guard<std::mutex> lk(run_mu_);  // lock order: run_mu_, then req_mu_ (finishJob)
    failRequest(*left, "the node is shutting down", false);
  }
  done_cv_.notify_all();
  spinner_->stop();
  svc_spinner_->stop();
}

/// Builds the requested run: ends the current one, generates or reuses the
/// berm (abortable: a signal, a cancel, a newer request), settles the truck.
void SimNode::startRequested(RunRequest req) {
  {
    std::lock_guard<std::mutex> lk(run_mu_);
    if (run_ && !ended_) endRun(req.origin == "reset" ? "reset" : "superseded by a new run");
    closeBag();
    cur_ = req;
    ended_ = true;
  }
  abort_run_ = false;
  {
    std::lock_guard<std::mutex> rl(req_mu_);
    abort_reason_.clear();
  }
  try {
    if (!req.bag.empty()) {
      std::lock_guard<std::mutex> lk(run_mu_);
      openBag(req.bag);  // before the generation: a signal during it still leaves an indexed bag
    }
    ScenarioSpec spec = prepareBerm(req);
    setState(berm_sim::NodeStatus::STARTING, "settling the truck and placing it");
    ROS_INFO("berm_sim_node: %s run at %.1f km/h: settling the truck and placing it", scenarioName(spec.scenario),
             spec.speed_kmh);
    auto run = std::make_unique<ScenarioRun>(spec);
    if (!keepGoing()) throw RunAborted("the node is shutting down");
    if (abort_run_) throw RunAborted("cancelled");
    installRun(req, std::move(run));
  } catch (const RunAborted& e) {
    std::string why = e.what();
    {
      std::lock_guard<std::mutex> rl(req_mu_);
      if (!abort_reason_.empty()) why = abort_reason_;
    }
    ROS_INFO("berm_sim_node: run not started: %s", why.c_str());
    std::lock_guard<std::mutex> lk(run_mu_);
    closeBag();
    failRequest(req, why, why == "cancelled");
    setState(berm_sim::NodeStatus::IDLE, why);
  } catch (const std::exception& e) {
    ROS_ERROR("berm_sim_node: the run could not start: %s", e.what());
    std::lock_guard<std::mutex> lk(run_mu_);
    closeBag();
    {
      std::lock_guard<std::mutex> sl(stat_mu_);
      last_error_ = e.what();
    }
    failRequest(req, e.what(), false);
    setState(berm_sim::NodeStatus::ERROR, e.what());
  }
}

ScenarioSpec SimNode::prepareBerm(const RunRequest& req) {
  ScenarioSpec spec = specFromParams(req.p);
  checkParticles(req.p, spec);
  if (!spec.berm_file.empty()) return spec;
  if (!cached_berm_.empty() && fileExists(cached_berm_)) {
    // ~reset, or a run whose berm would be the same (geometry, PSD, seed,
    // generation settings: checkScenarioBerm): the generation is
    // deterministic, so the saved berm is that berm.
    bool same = req.reuse_berm;
    try {
      if (!same) checkScenarioBerm(spec, cached_berm_);
      same = true;
    } catch (const std::exception&) {
    }
    if (same) {
      ROS_INFO("berm_sim_node: the berm of the last run is this run's: reused (%s)", cached_berm_.c_str());
      spec.berm_file = cached_berm_;
      return spec;
    }
  }
  // Generate once and keep the file: ~reset restarts from the same berm.
  // It goes into the run's output folder (removed when the node ends), not
  // /tmp, where another user could have planted the name.
  if (!cached_berm_.empty()) std::remove(cached_berm_.c_str());
  cached_berm_.clear();
  makeDirectories(req.p.out_dir);
  const std::string file =
      req.p.out_dir + "/berm_sim_node_" + std::to_string(::getpid()) + "_" + std::to_string(runs_started_) + ".berm";
  ROS_INFO("berm_sim_node: generating the %s berm (H %.2f m, %s resolution)", spec.berm.type.c_str(),
           spec.berm.height, spec.resolution.c_str());
  {
    std::lock_guard<std::mutex> sl(stat_mu_);
    gen_progress_ = 0.0;
    gen_phase_ = "starting";
  }
  setState(berm_sim::NodeStatus::GENERATING_BERM, "starting", 0.0);
  next_gen_report_ = ros::WallTime::now();
  FillProgressPrinter printer("berm_sim_node: berm", 10.0);
  spec.berm_progress = [this, &printer](const FillProgress& fp) {
    printer(fp);
    onBermProgress(fp);
  };
  generateScenarioBerm(spec, file);
  spec.berm_progress = nullptr;
  cached_berm_ = file;
  spec.berm_file = file;
  return spec;
}

/// Called by the generation after every settling step: ends it when asked
/// (throws RunAborted), reports its progress about twice a second.
void SimNode::onBermProgress(const FillProgress& fp) {
  if (!keepGoing()) throw RunAborted("the node is shutting down");
  if (abort_run_) throw RunAborted("cancelled");
  const ros::WallTime t = ros::WallTime::now();
  if (t < next_gen_report_) return;
  next_gen_report_ = t + ros::WallDuration(0.5);
  const double placed = fp.particles + fp.pending > 0 ? double(fp.particles) / double(fp.particles + fp.pending) : 0.0;
  const std::string phase = fillProgressPhase(fp);
  {
    std::lock_guard<std::mutex> sl(stat_mu_);
    gen_progress_ = placed;
    gen_phase_ = describeFillProgress(fp);
  }
  setState(berm_sim::NodeStatus::GENERATING_BERM, phase, placed);
  std::lock_guard<std::mutex> rl(req_mu_);
  if (cur_.has_goal && goal_active_) {
    berm_sim::RunScenarioFeedback fb;
    fb.state = berm_sim::NodeStatus::GENERATING_BERM;
    fb.progress = placed;
    active_goal_.publishFeedback(fb);
  }
}

void SimNode::installRun(const RunRequest& req, std::unique_ptr<ScenarioRun> run) {
  std::lock_guard<std::mutex> lk(run_mu_);
  started_ticket_ = req.ticket;
  start_ok_ = true;
  if (run_) clock_offset_ = clock_offset_ + run_->time() + run_->spec().h;  // /clock goes on forward
  ++runs_started_;
  recorder_.reset();
  run_ = std::move(run);
  run_p_ = req.p;
  spec_ = run_->spec();
  {
    std::lock_guard<std::mutex> sl(stat_mu_);
    diag_sweeps_cap_ = spec_.iterations;
    diag_tolerance_ = spec_.tolerance;
    blow_up_ = false;
  }
  drive_torque_ = 0.0;  // a new run starts as the scenario's: neutral, no brake
  if (run_p_.render) {
    const RunRenderOptions ro = renderOptions(run_p_);
    const std::string dir = run_p_.out_dir + "/" + scenarioName(spec_.scenario) + "_" + std::to_string(runs_started_) + "_frames";
    recorder_ = std::make_unique<FrameRecorder>(dir, *run_, ro);
    recorder_->on_frame = [this](const Image& img, const Camera& cam) { publishCamera(img, cam); };
    ROS_INFO("berm_sim_node: rendering frames into %s", dir.c_str());
  }
  ended_ = false;
  next_output_ = next_particles_ = 0.0;
  next_feedback_ = 0.0;
  particle_clouds_ = 0;
  trackers_ = WheelTrackers(run_->tyres().size());
  wall_start_ = ros::WallTime::now();
  sim_at_wall_start_ = 0.0;
  tf_static_->sendTransform(staticTransforms(*run_, p_.frames, now()));
  bag_static_pending_ = true;
  publishBerm();
  publishAll(true);
  publishFeedback();
  setState(paused_ ? berm_sim::NodeStatus::PAUSED : berm_sim::NodeStatus::RUNNING);
}

bool SimNode::stepOnce() {
  if (ended_ || !run_) return false;
  // A drive torque needs the gear: the scenarios run in neutral (model.md
  // section 4), so ~truck_cmd engages it while the drive torque is not 0.
  Truck& truck = run_->truck();
  const bool geared = drive_torque_ != 0.0;
  if (truck.gearEngaged() != geared && truck.hasGearBox()) truck.setGearEngaged(run_->world(), geared);
  truck.applyDriveTorque(run_->world(), drive_torque_);
  const bool more = run_->step();
  trackers_.update(*run_);
  if (recorder_ && more) recorder_->frame(*run_);
  if (more && run_->time() >= next_feedback_ - 1e-9) {
    // A long run shows that it advances (every 0.5 s simulated).
    const Body& chassis = run_->world().body(run_->truck().chassis());
    ROS_INFO("berm_sim_node: t %.1f s simulated, truck %.1f km/h, %.0f s wall", run_->time(), chassis.v.norm() * 3.6,
             (ros::WallTime::now() - wall_start_).toSec());
    publishFeedback();
  }
  publishClock();
  publishAll(false);
  if (!more) endRun("");
  return more;
}

void SimNode::publishFeedback() {
  next_feedback_ = std::floor(run_->time() / 0.5 + 1e-6) * 0.5 + 0.5;
  {
    std::lock_guard<std::mutex> sl(stat_mu_);
    status_.run_time = run_->time();
  }
  std::lock_guard<std::mutex> rl(req_mu_);
  if (!cur_.has_goal || !goal_active_) return;
  const World& w = run_->world();
  berm_sim::RunScenarioFeedback fb;
  fb.state = paused_ ? berm_sim::NodeStatus::PAUSED : berm_sim::NodeStatus::RUNNING;
  fb.progress = 1.0;
  fb.run_time = run_->time();
  fb.speed_kmh = w.body(run_->truck().chassis()).v.norm() * 3.6;
  fb.front_wheel_x = -1e300;
  fb.climb = 0.0;
  for (std::size_t k = 0; k < run_->tyres().size(); ++k) {
    fb.front_wheel_x = std::max(fb.front_wheel_x, w.body(run_->tyres()[k]).pose.pos.x());
    if (trackers_.touched[k]) fb.climb = std::max(fb.climb, w.body(run_->tyres()[k]).pose.pos.z() - trackers_.first_z[k]);
  }
  fb.sweeps = w.stats().solve.iterations;
  const double wall = (ros::WallTime::now() - wall_start_).toSec(), sim = run_->time() - sim_at_wall_start_;
  fb.eta_s = sim > 0.0 ? (spec_.max_time_s - run_->time()) * wall / sim : 0.0;
  active_goal_.publishFeedback(fb);
}

/// Ends the current run (run_mu_ held): its result, its goal or caller, its
/// bag. `reason` "": the run's own end (stopped, passed, time_limit).
void SimNode::endRun(const std::string& reason) {
  ended_ = true;
  const ScenarioResult r = run_->finish();
  last_result_ = runResultMsg(r);
  const bool own = reason.empty(), failed = reason.rfind("error: ", 0) == 0;
  if (!own) last_result_.end_reason = failed ? "error" : (reason == "cancelled" ? "cancelled" : "aborted");
  result_pub_.publish(last_result_);
  record(pnh_.getNamespace() + "/result", last_result_);
  ROS_INFO("berm_sim_node: run ended (%s): C1 %s, C2 %s, stopping position %.2f m, %.1f s simulated, %.0f s wall",
           own ? r.end_reason.c_str() : reason.c_str(), r.criteria.passed_c1 ? "passed" : "held",
           r.lines.c2_applies ? (r.criteria.passed_c2 ? "passed" : "held") : "n/a", r.criteria.max_wheel_pos_m,
           run_->time(), r.wall_s);
  if (recorder_) {
    ROS_INFO("berm_sim_node: rendered %s", recorder_->finish(*run_).c_str());
    recorder_.reset();
  }
  if (own) {
    std::printf("%s\n", scenarioJson(r).c_str());
    std::fflush(stdout);
  }
  RunOutcome out;
  out.ticket = cur_.ticket;
  out.success = own;
  out.cancelled = reason == "cancelled";
  out.message = own ? r.end_reason : reason;
  out.bag = bag_file_;
  out.result = last_result_;
  closeBag();
  setState(failed ? berm_sim::NodeStatus::ERROR : berm_sim::NodeStatus::DONE, out.message);
  finishJob(out);
}

/// A request that never became a run (run_mu_ held).
void SimNode::failRequest(const RunRequest& req, const std::string& what, bool cancelled) {
  started_ticket_ = std::max(started_ticket_, req.ticket);
  start_ok_ = false;
  RunOutcome out;
  out.ticket = req.ticket;
  out.cancelled = cancelled;
  out.message = what;
  out.bag = req.bag;
  RunRequest keep = cur_;
  cur_ = req;
  finishJob(out);
  cur_ = keep;
}

/// Tells the goal or the ~run_scenario caller of the current request.
void SimNode::finishJob(RunOutcome out) {
  std::lock_guard<std::mutex> rl(req_mu_);
  if (cur_.has_goal && goal_active_ && active_goal_ == cur_.goal) {
    berm_sim::RunScenarioResult res;
    res.success = out.success;
    res.message = out.message;
    res.bag = out.bag;
    res.result = out.result;
    if (out.success) active_goal_.setSucceeded(res, out.message);
    else if (out.cancelled) active_goal_.setCanceled(res, out.message);
    else active_goal_.setAborted(res, out.message);
    goal_active_ = false;
  }
  if (cur_.origin == "service") {
    goal_active_ = false;
    outcomes_.push_back(out);
    done_cv_.notify_all();
  }
}

// --------------------------------------------------------- publications ----

ros::Time SimNode::now() const { return ros::Time(clock_offset_ + (run_ ? run_->time() : 0.0)); }

template <class M>
void SimNode::record(const std::string& topic, const M& msg) {
  if (!bag_ || !recordsTopic(run_p_.record_topics, topic)) return;
  bag_->write(topic, now(), msg);
}

void SimNode::publishCamera(const Image& img, const Camera& cam) {
  if (camera_pub_.getNumSubscribers() == 0) return;
  sensor_msgs::Image im;
  sensor_msgs::CameraInfo info;
  cameraMessages(img, cam, now(), im, info, p_.frames.camera_optical);
  camera_pub_.publish(im, info);
  tf_->sendTransform(cameraTransforms(cam, p_.frames, now()));
}

void SimNode::publishClock() {
  std::lock_guard<std::mutex> cl(clock_mu_);
  rosgraph_msgs::Clock c;
  c.clock = now();
  clock_now_ = c.clock.toSec();
  last_clock_wall_ = ros::WallTime::now();
  clock_pub_.publish(c);
}

/// While no run steps (idle, generating, settling, paused, ended) /clock
/// repeats its last value a few times a second: time stands still but is
/// valid for nodes that start now (actionlib clients wait for a valid time).
void SimNode::onClockTimer(const ros::WallTimerEvent&) {
  std::lock_guard<std::mutex> cl(clock_mu_);
  if ((ros::WallTime::now() - last_clock_wall_).toSec() < 0.2) return;
  rosgraph_msgs::Clock c;
  c.clock = ros::Time(clock_now_);
  clock_pub_.publish(c);
}

void SimNode::publishTf() {
  const ros::Time t = now();
  tf2_msgs::TFMessage tfm;
  tfm.transforms = linkTransforms(*run_, p_.frames, t);
  tf_->sendTransform(tfm.transforms);  // one TFMessage
  record("/tf", tfm);
  const sensor_msgs::JointState js = jointState(*run_, t);
  joint_pub_.publish(js);
  record("/joint_states", js);
  const nav_msgs::Odometry od = odometry(*run_, p_.frames, t);
  odom_pub_.publish(od);
  record(pnh_.getNamespace() + "/odom", od);
}

void SimNode::publishWheels() {
  const berm_sim::WheelStates ws = wheelStates(*run_, trackers_, now(), p_.frames.world);
  wheels_pub_.publish(ws);
  record(pnh_.getNamespace() + "/wheel_states", ws);
}

void SimNode::publishStats() {
  berm_sim::SolverReport st = solverStats(*run_, now());
  const double wall = (ros::WallTime::now() - wall_start_).toSec();
  st.real_time_factor = wall > 0.0 ? (run_->time() - sim_at_wall_start_) / wall : 0.0;
  stats_pub_.publish(st);
  record(pnh_.getNamespace() + "/solver_stats", st);
  std::lock_guard<std::mutex> sl(stat_mu_);
  last_stats_ = st;
  status_.run_time = run_->time();
}

void SimNode::publishParticles() {
  const bool want_bag = bag_ && recordsTopic(run_p_.record_topics, pnh_.getNamespace() + "/particles") &&
                        particle_clouds_ % run_p_.record_particle_decimation == 0;
  const bool want_topic = particles_pub_.getNumSubscribers() > 0;
  ++particle_clouds_;
  if (!want_bag && !want_topic) return;
  const sensor_msgs::PointCloud2 pc = particleCloud(run_->world(), now(), p_.frames.world);
  if (want_topic) particles_pub_.publish(pc);
  if (want_bag) bag_->write(pnh_.getNamespace() + "/particles", now(), pc);
}

void SimNode::publishBerm() {
  const visualization_msgs::MarkerArray m = bermMarkers(run_->geometry(), run_->partial().lines, now(), p_.frames.world);
  berm_pub_.publish(m);
  record(pnh_.getNamespace() + "/berm", m);
}

void SimNode::publishAll(bool force) {
  const double t = run_->time();
  if (bag_ && bag_static_pending_) {
    tf2_msgs::TFMessage st;
    st.transforms = staticTransforms(*run_, p_.frames, now());
    record("/tf_static", st);
    bag_static_pending_ = false;
  }
  if (force || t >= next_output_ - 1e-9) {
    publishTf();
    publishWheels();
    publishStats();
    next_output_ = std::max(next_output_ + 1.0 / run_p_.output_rate, t);
  }
  if (force || t >= next_particles_ - 1e-9) {
    publishParticles();
    next_particles_ = std::max(next_particles_ + 1.0 / run_p_.particles_rate, t);
  }
}

// ------------------------------------------------------------------ bag ----

/// The bag of a run: `asked`, or OUT_DIR/SCENARIO_BERM_HH_VKMH.bag; a name
/// this node wrote before gets _2, _3, ... (each run its own bag).
std::string SimNode::bagFor(const NodeParams& p, const std::string& asked) {
  const std::string base = asked.empty() ? defaultBagName(p.out_dir, p.scenario, p.berm, p.height, p.speed_kmh) : asked;
  std::string name = base;
  for (int n = 2; bags_written_.count(name); ++n) {
    const std::string stem = base.size() > 4 && base.compare(base.size() - 4, 4, ".bag") == 0 ? base.substr(0, base.size() - 4) : base;
    name = stem + "_" + std::to_string(n) + ".bag";
  }
  bags_written_.insert(name);
  return name;
}

void SimNode::openBag(const std::string& file) {
  bag_file_ = file;
  const std::size_t slash = bag_file_.rfind('/');
  if (slash != std::string::npos && slash > 0) makeDirectories(bag_file_.substr(0, slash));
  bag_ = std::make_unique<rosbag::Bag>();
  bag_->open(bag_file_, rosbag::bagmode::Write);
  bag_->setCompression(rosbag::compression::LZ4);
  bag_static_pending_ = true;
  ROS_INFO("berm_sim_node: recording to %s", bag_file_.c_str());
}

void SimNode::closeBag() {
  if (!bag_) return;
  bag_->close();
  bag_.reset();
  ROS_INFO("berm_sim_node: bag closed: %s", bag_file_.c_str());
}

// ------------------------------------------------ status, diagnostics ----

void SimNode::setState(const std::string& state, const std::string& message, double progress) {
  {
    std::lock_guard<std::mutex> sl(stat_mu_);
    status_.state = state;
    status_.message = message;
    status_.progress = progress;
    status_.run = runLabel(cur_.p);
    status_.goal = cur_.origin == "goal" || cur_.origin == "service";
  }
  publishStatus();
}

void SimNode::publishStatus() {
  berm_sim::NodeStatus s;
  {
    std::lock_guard<std::mutex> sl(stat_mu_);
    if (status_.state == berm_sim::NodeStatus::RUNNING && paused_) status_.state = berm_sim::NodeStatus::PAUSED;
    if (status_.state == berm_sim::NodeStatus::PAUSED && !paused_) status_.state = berm_sim::NodeStatus::RUNNING;
    status_.header.stamp = ros::Time(clock_offset_ + status_.run_time);
    s = status_;
  }
  status_pub_.publish(s);
}

void SimNode::onDiagTimer(const ros::WallTimerEvent&) {
  publishStatus();
  diag_->force_update();
}

void SimNode::diagRun(diagnostic_updater::DiagnosticStatusWrapper& s) {
  std::lock_guard<std::mutex> sl(stat_mu_);
  using diagnostic_msgs::DiagnosticStatus;
  if (status_.state == berm_sim::NodeStatus::ERROR) s.summary(DiagnosticStatus::ERROR, "error: " + status_.message);
  else if (status_.state == berm_sim::NodeStatus::GENERATING_BERM)
    s.summaryf(DiagnosticStatus::OK, "generating the berm: %.0f %% placed", 100.0 * status_.progress);
  else s.summary(DiagnosticStatus::OK, status_.state + (status_.message.empty() ? "" : ": " + status_.message));
  s.add("state", status_.state);
  s.add("run", status_.run);
  s.add("run time [s]", status_.run_time);
  s.add("real-time factor", last_stats_.real_time_factor);
  s.add("berm generation progress", gen_progress_);
  s.add("berm generation phase", gen_phase_);
  s.add("goal", status_.goal ? "yes" : "no");
  if (!last_error_.empty()) s.add("last error", last_error_);
}

void SimNode::diagSolver(diagnostic_updater::DiagnosticStatusWrapper& s) {
  std::lock_guard<std::mutex> sl(stat_mu_);
  using diagnostic_msgs::DiagnosticStatus;
  const berm_sim::SolverReport& st = last_stats_;
  const int cap = diag_sweeps_cap_;
  const double tol = diag_tolerance_;
  if (blow_up_) s.summary(DiagnosticStatus::ERROR, "the run blew up: " + last_error_);
  else if (!std::isfinite(st.residual) || !std::isfinite(st.max_penetration))
    s.summary(DiagnosticStatus::ERROR, "non-finite solver state");
  else if (st.step > 0 && st.iterations >= cap && st.residual > tol)
    s.summaryf(DiagnosticStatus::WARN, "not converged: all %d sweeps used, residual %.3g m/s above %.3g", cap,
               st.residual, tol);
  else if (st.max_penetration > 0.05)
    s.summaryf(DiagnosticStatus::WARN, "large penetration %.3f m", st.max_penetration);
  else s.summary(DiagnosticStatus::OK, st.step > 0 ? "converged" : "no step yet");
  s.add("step", st.step);
  s.add("residual [m/s]", st.residual);
  s.add("sweeps used", st.iterations);
  s.add("sweeps allowed", cap);
  s.add("tolerance [m/s]", tol);
  s.add("max penetration [m]", st.max_penetration);
  s.add("real-time factor", st.real_time_factor);
  s.add("wall per step [s]", st.wall_per_step);
  s.add("particles", st.particles);
  s.add("contacts", st.sphere_contacts + st.body_contacts);
}

bool SimNode::busy(std::string& why) const {
  std::lock_guard<std::mutex> sl(stat_mu_);
  if (status_.state == berm_sim::NodeStatus::GENERATING_BERM) {
    why = "busy: generating the berm (" + fmt("%.0f", 100.0 * status_.progress) + " % placed, " + status_.message +
          "); try again when ~status says running or paused";
    return true;
  }
  if (status_.state == berm_sim::NodeStatus::STARTING) {
    why = "busy: settling the truck for the next run; try again in a few seconds";
    return true;
  }
  return false;
}

// ------------------------------------------------------------ callbacks ----

bool SimNode::onPause(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
  paused_ = true;
  std::string why;
  res.success = true;
  if (busy(why)) {
    res.message = "paused: the run will start paused (" + why + ")";
  } else {
    std::lock_guard<std::mutex> lk(run_mu_);
    res.message = "paused at run time " + std::to_string(run_ ? run_->time() : 0.0) + " s";
  }
  publishStatus();
  return true;
}

bool SimNode::onUnpause(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
  std::string why;
  res.success = true;
  if (busy(why)) {
    paused_ = false;
    res.message = "unpaused: the run will start running (" + why + ")";
  } else {
    std::lock_guard<std::mutex> lk(run_mu_);
    paused_ = false;
    wall_start_ = ros::WallTime::now();
    sim_at_wall_start_ = run_ ? run_->time() : 0.0;
    res.message = ended_ ? "the run has ended (~reset restarts it)" : "running";
  }
  publishStatus();
  return true;
}

bool SimNode::onReset(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
  std::string why;
  res.success = false;
  if (busy(why)) {
    res.message = why;
    return true;
  }
  RunRequest req;
  {
    std::lock_guard<std::mutex> rl(req_mu_);
    if (goal_active_) {
      res.message = "busy: a ~run_scenario goal is running (cancel it first)";
      return true;
    }
  }
  {
    std::lock_guard<std::mutex> lk(run_mu_);
    if (!run_) {
      res.message = "no run to reset yet";
      return true;
    }
    req.p = run_p_;
    req.origin = "reset";
    req.reuse_berm = true;
    if (run_p_.record) req.bag = resetBagName(cur_.bag.empty() ? bagFor(run_p_, run_p_.bag) : cur_.bag, runs_started_);
  }
  // Wait for the restart (the berm is reused: the truck's settling only).
  const std::uint64_t ticket = submit(req);
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(300);
  while (keepGoing() && ros::WallTime::now() < end) {
    {
      std::lock_guard<std::mutex> lk(run_mu_);
      if (started_ticket_ >= ticket) break;  // installed or failed
    }
    ros::WallDuration(0.01).sleep();
  }
  std::lock_guard<std::mutex> lk(run_mu_);
  res.success = started_ticket_ == ticket && start_ok_;
  std::lock_guard<std::mutex> sl(stat_mu_);
  res.message = res.success ? "reset: the run restarts at run time 0 (/clock " + std::to_string(now().toSec()) + " s)"
                            : "reset failed: " + status_.message;
  return true;
}

bool SimNode::onStep(berm_sim::Step::Request& req, berm_sim::Step::Response& res) {
  res.success = false;
  std::string why;
  if (busy(why)) {
    res.message = why;
    return true;
  }
  std::lock_guard<std::mutex> lk(run_mu_);
  if (!paused_) {
    res.message = "~step needs the node paused (call ~pause first)";
  } else if (req.steps == 0 || req.steps > 1000000) {
    res.message = "steps must be in [1, 1000000]";
  } else if (ended_ || !run_) {
    res.message = "the run has ended (~reset restarts it)";
  } else {
    std::uint32_t n = 0;
    try {
      while (n < req.steps && keepGoing() && stepOnce()) ++n;
      if (n < req.steps && ended_) ++n;  // the step that ended the run counts
      res.success = true;
      res.message = "stepped " + std::to_string(n) + " step(s)" + (ended_ ? "; the run has ended" : "");
    } catch (const std::exception& e) {
      endRun(std::string("error: ") + e.what());
      res.message = std::string("the run failed: ") + e.what();
    }
  }
  res.sim_time = run_ ? run_->time() : 0.0;
  return true;
}

void SimNode::onTruckCmd(const berm_sim::TruckCmd::ConstPtr& msg) {
  // The truck's own bounds (study/truck.h), as for every torque set on it.
  const std::string bad = truckTorqueError(msg->drive_torque, msg->brake_torque);
  if (!bad.empty()) {
    ROS_WARN("berm_sim_node: ~truck_cmd ignored: %s", bad.c_str());
    return;
  }
  if (msg->steering_angle != 0.0) {
    ROS_WARN("berm_sim_node: ~truck_cmd: steering is not modelled (the truck has no steering joints); "
             "steering_angle must be 0, ignored");
    return;
  }
  std::string why;
  if (busy(why)) {
    ROS_WARN("berm_sim_node: ~truck_cmd ignored: %s", why.c_str());
    return;
  }
  std::lock_guard<std::mutex> lk(run_mu_);
  if (!run_ || ended_) {
    ROS_WARN("berm_sim_node: ~truck_cmd ignored: no run is going on");
    return;
  }
  drive_torque_ = msg->drive_torque;
  run_->truck().setBrakeTorque(run_->world(), msg->brake_torque);
}

/// Queues a run request (it ends the current run or generation) and
/// returns its ticket.
std::uint64_t SimNode::submit(RunRequest req) {
  std::lock_guard<std::mutex> rl(req_mu_);
  req.ticket = next_ticket_++;
  if (pending_ && pending_->has_goal && !(req.has_goal && pending_->goal == req.goal)) {
    berm_sim::RunScenarioResult r;
    r.message = "superseded before it started";
    pending_->goal.setAborted(r, r.message);
  }
  pending_ = std::make_unique<RunRequest>(req);
  abort_reason_ = "superseded by a new run";
  abort_run_ = true;
  return req.ticket;
}

RunOutcome SimNode::waitFor(std::uint64_t ticket) {
  std::unique_lock<std::mutex> rl(req_mu_);
  for (;;) {
    for (auto it = outcomes_.begin(); it != outcomes_.end(); ++it) {
      if (it->ticket != ticket) continue;
      RunOutcome o = *it;
      outcomes_.erase(it);
      return o;
    }
    if (!keepGoing()) {
      RunOutcome o;
      o.message = "the node is shutting down";
      return o;
    }
    done_cv_.wait_for(rl, std::chrono::milliseconds(100));
  }
}

void SimNode::onGoal(RunGoalHandle gh) {
  berm_sim::RunScenarioResult r;
  RunRequest req;
  try {
    req.p = mergeGoal(p_, *gh.getGoal());
  } catch (const std::exception& e) {
    r.message = e.what();
    ROS_WARN("berm_sim_node: goal rejected: %s", e.what());
    gh.setRejected(r, r.message);
    return;
  }
  {
    std::lock_guard<std::mutex> rl(req_mu_);
    if (goal_active_) {
      r.message = "busy: another run_scenario goal or service call is running (cancel it first)";
      gh.setRejected(r, r.message);
      return;
    }
    goal_active_ = true;
    active_goal_ = gh;
  }
  std::string bag;
  {
    std::lock_guard<std::mutex> lk(run_mu_);
    bag = req.p.record ? bagFor(req.p, req.p.bag) : "";
  }
  gh.setAccepted("starting " + runLabel(req.p));
  req.origin = "goal";
  req.bag = bag;
  req.has_goal = true;
  req.goal = gh;
  paused_ = false;  // a goal runs at once (~pause pauses it)
  submit(req);
}

void SimNode::onCancel(RunGoalHandle gh) {
  std::lock_guard<std::mutex> rl(req_mu_);
  if (!goal_active_ || !(active_goal_ == gh)) return;
  if (pending_ && pending_->has_goal && pending_->goal == gh) {
    berm_sim::RunScenarioResult r;
    r.message = "cancelled before it started";
    gh.setCanceled(r, r.message);
    pending_.reset();
    goal_active_ = false;
    return;
  }
  abort_reason_ = "cancelled";
  abort_run_ = true;
}

bool SimNode::onRunScenario(berm_sim::RunScenario::Request& req, berm_sim::RunScenario::Response& res) {
  RunRequest r;
  try {
    r.p = mergeServiceRequest(p_, req);
  } catch (const std::exception& e) {
    res.success = false;
    res.message = e.what();
    ROS_WARN("berm_sim_node: ~run_scenario refused: %s", e.what());
    return true;
  }
  {
    std::lock_guard<std::mutex> rl(req_mu_);
    if (goal_active_) {
      res.success = false;
      res.message = "busy: a run_scenario goal or service call is running";
      return true;
    }
    goal_active_ = true;
  }
  {
    std::lock_guard<std::mutex> lk(run_mu_);
    r.bag = r.p.record ? bagFor(r.p, "") : "";
  }
  r.origin = "service";
  paused_ = false;
  const RunOutcome o = waitFor(submit(r));
  res.success = o.success;
  res.message = o.message;
  res.result = o.result;
  return true;
}

}  // namespace berm_sim
