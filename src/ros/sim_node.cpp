#include "berm_sim/ros/sim_node.h"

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
#include "berm_sim/assets/berm_file.h"
#include "berm_sim/assets/output_files.h"
#include "berm_sim/core/world.h"
#include "berm_sim/study/truck.h"

namespace berm_sim {

namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument(what);
}

/// The renderer's options from the node's parameters.
RunRenderOptions renderOptions(const NodeParams& p) {
  RunRenderOptions ro;
  ro.camera = p.camera;
  ro.fps = p.render_fps;
  ro.width = p.render_width;
  ro.height = p.render_height;
  return ro;
}

/// Checks the parameters a run is built from; the message names the parameter.
void validateParams(const NodeParams& p) {
  require(p.scenario == "S1" || p.scenario == "S2" || p.scenario == "S3" || p.scenario == "S4",
          "~scenario must be S1, S2, S3 or S4, got '" + p.scenario + "'");
  require(p.berm == "tri" || p.berm == "tra1" || p.berm == "tra2", "~berm must be tri, tra1 or tra2, got '" + p.berm + "'");
  require(p.height > 0.0 && p.height <= 10.0, "~height must be in (0, 10] m");
  require(p.top_width < 0.0 || p.top_width <= 20.0, "~top_width must be at most 20 m (negative: the geometry's)");
  require(p.speed_kmh > 0.0 && p.speed_kmh <= 200.0, "~speed_kmh must be in (0, 200] km/h");
  require(p.angle_deg < 0.0 || p.angle_deg <= 90.0, "~angle_deg must be in [0, 90] deg (negative: the scenario's)");
  require(p.length == 0.0 || (p.length >= 5.0 && p.length <= 200.0), "~length must be 0 (default) or in [5, 200] m");
  require(std::any_of(std::begin(kResolutionPresets), std::end(kResolutionPresets),
                      [&](const ResolutionPreset& r) { return p.resolution == r.name; }),
          "~resolution must be " + resolutionNames() + ", got '" + p.resolution + "'");
  require(p.load == "loaded" || p.load == "empty", "~load must be loaded or empty");
  require(p.max_sim_time_s > 0.0 && p.max_sim_time_s <= 600.0, "~max_sim_time_s must be in (0, 600] s");
  require(p.max_particles >= 1, "~max_particles must be at least 1");
  char bound[96];
  std::snprintf(bound, sizeof bound, "~max_time must be in (0, %g] s (~max_sim_time_s)", p.max_sim_time_s);
  require(p.max_time > 0.0 && p.max_time <= p.max_sim_time_s, bound);
  require(p.h > 0.0 && p.h <= 0.01, "~h must be in (0, 0.01] s");
  require(p.iterations >= 1 && p.iterations <= 10000, "~iterations must be in [1, 10000]");
  require(p.threads >= 1 && p.threads <= 256, "~threads must be in [1, 256]");
  require(p.output_rate > 0.0 && p.output_rate <= 1000.0, "~output_rate must be in (0, 1000] Hz");
  require(p.particles_rate > 0.0 && p.particles_rate <= 100.0, "~particles_rate must be in (0, 100] Hz");
  require(p.record_particle_decimation >= 1, "~record_particle_decimation must be at least 1");
  if (!p.berm_file.empty()) require(fileExists(p.berm_file), "~berm_file: no such file '" + p.berm_file + "'");
  try {
    validate(renderOptions(p));
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("~camera/~render_fps/~render_width/~render_height: ") + e.what());
  }
}

/// The run's particles within ~max_particles: a berm file's count (from its
/// header), or the estimate of the berm to generate (before generating it).
void checkParticles(const NodeParams& p, const ScenarioSpec& s) {
  const double n = s.berm_file.empty() ? estimatedBermParticles(s)
                                       : static_cast<double>(readBermStateHeader(s.berm_file).particle_count);
  char buf[200];
  std::snprintf(buf, sizeof buf, "the run would have %.0f particles%s, more than ~max_particles (%d)", n,
                s.berm_file.empty() ? " (estimated)" : "", p.max_particles);
  require(n <= p.max_particles, buf);
}

}  // namespace

std::atomic<bool> SimNode::shutdown_requested_{false};

void SimNode::requestShutdown() { shutdown_requested_ = true; }

SimNode::SimNode(ros::NodeHandle& nh, ros::NodeHandle& pnh) : nh_(nh), pnh_(pnh) {
  readParams();
  validateParams(p_);
  clock_pub_ = nh_.advertise<rosgraph_msgs::Clock>("/clock", 10);
  joint_pub_ = nh_.advertise<sensor_msgs::JointState>("joint_states", 10);
  wheels_pub_ = pnh_.advertise<berm_sim::WheelStates>("wheel_states", 10);
  particles_pub_ = pnh_.advertise<sensor_msgs::PointCloud2>("particles", 2);
  berm_pub_ = pnh_.advertise<visualization_msgs::MarkerArray>("berm", 1, true);
  stats_pub_ = pnh_.advertise<berm_sim::SolverReport>("solver_stats", 10);
  result_pub_ = pnh_.advertise<berm_sim::RunResult>("result", 1, true);
  pause_srv_ = pnh_.advertiseService("pause", &SimNode::onPause, this);
  unpause_srv_ = pnh_.advertiseService("unpause", &SimNode::onUnpause, this);
  reset_srv_ = pnh_.advertiseService("reset", &SimNode::onReset, this);
  step_srv_ = pnh_.advertiseService("step", &SimNode::onStep, this);
  run_srv_ = pnh_.advertiseService("run_scenario", &SimNode::onRunScenario, this);
  cmd_sub_ = pnh_.subscribe("truck_cmd", 10, &SimNode::onTruckCmd, this);
  tf_ = std::make_unique<tf2_ros::TransformBroadcaster>();
  tf_static_ = std::make_unique<tf2_ros::StaticTransformBroadcaster>();
  it_ = std::make_unique<image_transport::ImageTransport>(pnh_);
  camera_pub_ = it_->advertiseCamera("camera/image", 2);
  paused_ = !p_.autostart;

  spec_ = specFrom(p_);
  checkParticles(p_, spec_);
  if (p_.record) openBag(p_.bag.empty() ? defaultBagName(p_.out_dir, p_.scenario, p_.berm, p_.height, p_.speed_kmh) : p_.bag);
  startRun(spec_);
  tf_static_->sendTransform(staticTransforms(now()));
  pnh_.setParam("pid", static_cast<int>(::getpid()));
}

SimNode::~SimNode() {
  closeBag();
  if (!cached_berm_.empty()) std::remove(cached_berm_.c_str());
}

void SimNode::readParams() {
  pnh_.param<std::string>("scenario", p_.scenario, p_.scenario);
  pnh_.param<std::string>("berm", p_.berm, p_.berm);
  pnh_.param<std::string>("resolution", p_.resolution, p_.resolution);
  pnh_.param<std::string>("load", p_.load, p_.load);
  pnh_.param("height", p_.height, p_.height);
  pnh_.param("top_width", p_.top_width, p_.top_width);
  pnh_.param("speed_kmh", p_.speed_kmh, p_.speed_kmh);
  pnh_.param("angle_deg", p_.angle_deg, p_.angle_deg);
  pnh_.param("length", p_.length, p_.length);
  pnh_.param<std::string>("berm_file", p_.berm_file, p_.berm_file);
  pnh_.param("max_time", p_.max_time, p_.max_time);
  pnh_.param("max_sim_time_s", p_.max_sim_time_s, p_.max_sim_time_s);
  pnh_.param("max_particles", p_.max_particles, p_.max_particles);
  pnh_.param("h", p_.h, p_.h);
  pnh_.param("iterations", p_.iterations, p_.iterations);
  pnh_.param("threads", p_.threads, p_.threads);
  int seed = static_cast<int>(p_.seed);
  pnh_.param("seed", seed, seed);
  require(seed >= 0, "~seed must be >= 0");
  p_.seed = static_cast<std::uint64_t>(seed);
  pnh_.param("output_rate", p_.output_rate, p_.output_rate);
  pnh_.param("particles_rate", p_.particles_rate, p_.particles_rate);
  pnh_.param("real_time", p_.real_time, p_.real_time);
  pnh_.param("autostart", p_.autostart, p_.autostart);
  pnh_.param("exit_when_done", p_.exit_when_done, p_.exit_when_done);
  pnh_.param("record", p_.record, p_.record);
  pnh_.param<std::string>("bag", p_.bag, p_.bag);
  pnh_.param<std::string>("out_dir", p_.out_dir, p_.out_dir);
  pnh_.param("record_topics", p_.record_topics, p_.record_topics);
  pnh_.param("record_particle_decimation", p_.record_particle_decimation, p_.record_particle_decimation);
  pnh_.param("render", p_.render, p_.render);
  pnh_.param<std::string>("camera", p_.camera, p_.camera);
  pnh_.param("render_fps", p_.render_fps, p_.render_fps);
  pnh_.param("render_width", p_.render_width, p_.render_width);
  pnh_.param("render_height", p_.render_height, p_.render_height);
}

ScenarioSpec SimNode::specFrom(const NodeParams& p) const {
  ScenarioSpec s = studyScenarioSpec(p.scenario, p.berm, p.height, p.speed_kmh, p.resolution, p.length);
  if (p.top_width >= 0.0) s.berm.top_width = p.top_width;
  if (p.angle_deg >= 0.0) s.angle_deg = p.angle_deg;
  s.load_state = p.load;
  s.max_time_s = p.max_time;
  s.h = p.h;
  s.iterations = p.iterations;
  s.threads = p.threads;
  s.seed = p.seed;
  s.berm_file = p.berm_file;
  return s;
}

void SimNode::startRun(const ScenarioSpec& spec_in) {
  ScenarioSpec spec = spec_in;
  if (spec.berm_file.empty()) {
    // Generate once and keep the file: ~reset restarts from the same berm.
    // It goes into the run's output folder (removed when the node ends), not
    // /tmp, where another user could have planted the name.
    if (!cached_berm_.empty()) std::remove(cached_berm_.c_str());
    makeDirectories(p_.out_dir);
    cached_berm_ = p_.out_dir + "/berm_sim_node_" + std::to_string(::getpid()) + "_" + std::to_string(runs_started_) + ".berm";
    ROS_INFO("berm_sim_node: generating the %s berm (H %.2f m, %s resolution)", spec.berm.type.c_str(),
             spec.berm.height, spec.resolution.c_str());
    generateScenarioBerm(spec, cached_berm_);
    spec.berm_file = cached_berm_;
  }
  ++runs_started_;
  ROS_INFO("berm_sim_node: %s run at %.1f km/h: settling the truck and placing it", spec.scenario.c_str(),
           spec.speed_kmh);
  recorder_.reset();
  run_ = std::make_unique<ScenarioRun>(spec);
  drive_torque_ = 0.0;  // a new run starts as the scenario's: neutral, no brake
  spec_ = spec;
  if (p_.render) {
    const RunRenderOptions ro = renderOptions(p_);
    const std::string dir = p_.out_dir + "/" + spec.scenario + "_" + std::to_string(runs_started_) + "_frames";
    recorder_ = std::make_unique<FrameRecorder>(dir, *run_, ro);
    recorder_->on_frame = [this](const Image& img, const Camera& cam) {
      publishCamera(img, cam);
    };
    ROS_INFO("berm_sim_node: rendering frames into %s", dir.c_str());
  }
  ended_ = false;
  next_output_ = 0.0;
  next_particles_ = 0.0;
  next_progress_ = 0.5;
  particle_clouds_ = 0;
  trackers_ = WheelTrackers(run_->tyres().size());
  wall_start_ = ros::WallTime::now();
  sim_at_wall_start_ = 0.0;
  publishBerm();
  publishAll(true);
}

ros::Time SimNode::now() const { return ros::Time(clock_offset_ + run_->time()); }

template <class M>
void SimNode::record(const std::string& topic, const M& msg) {
  if (!bag_ || !recordsTopic(p_.record_topics, topic)) return;
  bag_->write(topic, now(), msg);
}

void SimNode::publishCamera(const Image& img, const Camera& cam) {
  if (camera_pub_.getNumSubscribers() == 0) return;
  sensor_msgs::Image im;
  sensor_msgs::CameraInfo info;
  cameraMessages(img, cam, now(), im, info);
  camera_pub_.publish(im, info);
  tf_->sendTransform(cameraTransform(cam, now()));
}

void SimNode::publishClock() {
  rosgraph_msgs::Clock c;
  c.clock = now();
  clock_pub_.publish(c);
}

void SimNode::publishTf() {
  const ros::Time t = now();
  tf2_msgs::TFMessage tfm;
  tfm.transforms = linkTransforms(*run_, t);
  for (const geometry_msgs::TransformStamped& ts : tfm.transforms) tf_->sendTransform(ts);
  record("/tf", tfm);
  sensor_msgs::JointState js = jointState(*run_, t);
  joint_pub_.publish(js);
  record("/joint_states", js);
}

void SimNode::publishWheels() {
  berm_sim::WheelStates ws = wheelStates(*run_, trackers_, now());
  wheels_pub_.publish(ws);
  record(pnh_.getNamespace() + "/wheel_states", ws);
}

void SimNode::publishStats() {
  berm_sim::SolverReport st = solverStats(*run_, now());
  const double wall = (ros::WallTime::now() - wall_start_).toSec();
  st.real_time_factor = wall > 0.0 ? (run_->time() - sim_at_wall_start_) / wall : 0.0;
  stats_pub_.publish(st);
  record(pnh_.getNamespace() + "/solver_stats", st);
}

void SimNode::publishParticles() {
  const bool want_bag = bag_ && recordsTopic(p_.record_topics, pnh_.getNamespace() + "/particles") &&
                        particle_clouds_ % p_.record_particle_decimation == 0;
  const bool want_topic = particles_pub_.getNumSubscribers() > 0;
  ++particle_clouds_;
  if (!want_bag && !want_topic) return;
  const sensor_msgs::PointCloud2 pc = particleCloud(run_->world(), now());
  if (want_topic) particles_pub_.publish(pc);
  if (want_bag) bag_->write(pnh_.getNamespace() + "/particles", now(), pc);
}

void SimNode::publishBerm() {
  const visualization_msgs::MarkerArray m = bermMarkers(run_->geometry(), run_->partial().lines, now());
  berm_pub_.publish(m);
  record(pnh_.getNamespace() + "/berm", m);
}

void SimNode::publishAll(bool force) {
  const double t = run_->time();
  if (bag_ && bag_static_pending_) {
    tf2_msgs::TFMessage st;
    st.transforms = staticTransforms(now());
    record("/tf_static", st);
    bag_static_pending_ = false;
  }
  if (force || t >= next_output_ - 1e-9) {
    publishTf();
    publishWheels();
    publishStats();
    next_output_ = std::max(next_output_ + 1.0 / p_.output_rate, t);
  }
  if (force || t >= next_particles_ - 1e-9) {
    publishParticles();
    next_particles_ = std::max(next_particles_ + 1.0 / p_.particles_rate, t);
  }
}

bool SimNode::stepOnce() {
  if (ended_) return false;
  // A drive torque needs the gear: the scenarios run in neutral (model.md
  // section 4), so ~truck_cmd engages it while the drive torque is not 0.
  Truck& truck = run_->truck();
  const bool geared = drive_torque_ != 0.0;
  if (truck.gearEngaged() != geared && truck.hasGearBox()) truck.setGearEngaged(run_->world(), geared);
  truck.applyDriveTorque(run_->world(), drive_torque_);
  const bool more = run_->step();
  trackers_.update(*run_);
  if (recorder_ && more) recorder_->frame(*run_);
  if (more && run_->time() >= next_progress_ - 1e-9) {
    // A long run shows that it advances (every 0.5 s simulated).
    const Body& chassis = run_->world().body(run_->truck().chassis());
    ROS_INFO("berm_sim_node: t %.1f s simulated, truck %.1f km/h, %.0f s wall", run_->time(), chassis.v.norm() * 3.6,
             (ros::WallTime::now() - wall_start_).toSec());
    next_progress_ += 0.5;
  }
  publishClock();
  publishAll(false);
  if (!more) endRun();
  return more;
}

void SimNode::endRun() {
  ended_ = true;
  const ScenarioResult r = run_->finish();
  last_result_ = runResultMsg(r);
  result_pub_.publish(last_result_);
  record(pnh_.getNamespace() + "/result", last_result_);
  ROS_INFO("berm_sim_node: run ended (%s): C1 %s, C2 %s, stopping position %.2f m, %.1f s simulated, %.0f s wall",
           r.end_reason.c_str(), r.criteria.passed_c1 ? "passed" : "held",
           r.lines.c2_applies ? (r.criteria.passed_c2 ? "passed" : "held") : "n/a", r.criteria.max_wheel_pos_m,
           r.stop_time_s, r.wall_s);
  if (recorder_) {
    ROS_INFO("berm_sim_node: rendered %s", recorder_->finish(*run_).c_str());
    recorder_.reset();
  }
  std::printf("%s\n", scenarioJson(r).c_str());
  std::fflush(stdout);
  closeBag();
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

void SimNode::spin() {
  while (ros::ok() && !shutdown_requested_) {
    ros::spinOnce();
    if (paused_ || ended_) {
      if (ended_ && p_.exit_when_done) break;
      ros::WallDuration(0.01).sleep();
      continue;
    }
    stepOnce();
    if (p_.real_time) {
      const double ahead = (run_->time() - sim_at_wall_start_) - (ros::WallTime::now() - wall_start_).toSec();
      if (ahead > 0.0) ros::WallDuration(ahead).sleep();
    }
  }
  closeBag();
}

bool SimNode::onPause(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
  paused_ = true;
  res.success = true;
  res.message = "paused at run time " + std::to_string(run_->time()) + " s";
  return true;
}

bool SimNode::onUnpause(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
  paused_ = false;
  wall_start_ = ros::WallTime::now();
  sim_at_wall_start_ = run_->time();
  res.success = true;
  res.message = ended_ ? "the run has ended (~reset restarts it)" : "running";
  return true;
}

bool SimNode::onReset(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
  closeBag();
  const double t = clock_offset_ + run_->time();
  try {
    clock_offset_ = t + spec_.h;  // /clock goes on forward
    startRun(spec_);
    if (p_.record) {
      openBag(resetBagName(bag_file_, runs_started_ - 1));
      publishBerm();
    }
  } catch (const std::exception& e) {
    res.success = false;
    res.message = std::string("reset failed: ") + e.what();
    return true;
  }
  res.success = true;
  res.message = "reset: the run restarts at run time 0 (/clock " + std::to_string(now().toSec()) + " s)";
  return true;
}

bool SimNode::onStep(berm_sim::Step::Request& req, berm_sim::Step::Response& res) {
  if (!paused_) {
    res.success = false;
    res.message = "~step needs the node paused (call ~pause first)";
  } else if (req.steps == 0 || req.steps > 1000000) {
    res.success = false;
    res.message = "steps must be in [1, 1000000]";
  } else if (ended_) {
    res.success = false;
    res.message = "the run has ended (~reset restarts it)";
  } else {
    std::uint32_t n = 0;
    while (n < req.steps && stepOnce()) ++n;
    if (n < req.steps && ended_) ++n;  // the step that ended the run counts
    res.success = true;
    res.message = "stepped " + std::to_string(n) + " step(s)" + (ended_ ? "; the run has ended" : "");
  }
  res.sim_time = run_->time();
  return true;
}

bool SimNode::onRunScenario(berm_sim::RunScenario::Request& req, berm_sim::RunScenario::Response& res) {
  NodeParams p = p_;
  if (!req.scenario.empty()) p.scenario = req.scenario;
  if (!req.berm.empty()) p.berm = req.berm;
  if (req.height != 0.0) p.height = req.height;
  if (req.top_width != 0.0) p.top_width = req.top_width;
  if (req.speed_kmh != 0.0) p.speed_kmh = req.speed_kmh;
  if (req.angle_deg != 0.0) p.angle_deg = req.angle_deg;
  if (!req.resolution.empty()) p.resolution = req.resolution;
  if (!req.berm_file.empty()) p.berm_file = req.berm_file;
  if (req.length != 0.0) p.length = req.length;
  if (req.max_time != 0.0) p.max_time = req.max_time;
  try {
    require(std::isfinite(p.height) && std::isfinite(p.speed_kmh) && std::isfinite(p.angle_deg) &&
                std::isfinite(p.top_width) && std::isfinite(p.length) && std::isfinite(p.max_time),
            "request: numbers must be finite");
    validateParams(p);
    const ScenarioSpec spec = specFrom(p);
    checkParticles(p, spec);
    const double t = clock_offset_ + run_->time();
    clock_offset_ = t + spec_.h;
    startRun(spec);
    while (ros::ok() && !shutdown_requested_ && stepOnce()) {
    }
    if (!ended_) throw std::runtime_error("the node is shutting down");
  } catch (const std::exception& e) {
    res.success = false;
    res.message = e.what();
    ROS_WARN("berm_sim_node: ~run_scenario refused: %s", e.what());
    return true;
  }
  res.success = true;
  res.message = last_result_.end_reason;
  res.result = last_result_;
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
  drive_torque_ = msg->drive_torque;
  run_->truck().setBrakeTorque(run_->world(), msg->brake_torque);
}

}  // namespace berm_sim
