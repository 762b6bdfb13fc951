#include "berm_sim/ros/node_params.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "berm_sim/assets/berm_file.h"
#include "berm_sim/assets/output_files.h"

namespace berm_sim {

namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument(what);
}

std::string fmtG(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

void validateFrames(const FrameNames& f) {
  for (const auto& n : {std::make_pair("~world_frame", &f.world), std::make_pair("~odom_frame", &f.odom),
                        std::make_pair("~base_frame", &f.base)}) {
    require(!n.second->empty() && n.second->find_first_of(" \t/") == std::string::npos,
            std::string(n.first) + " must be a frame name without '/' or spaces, got '" + *n.second + "'");
  }
  require(f.world != f.odom, "~world_frame and ~odom_frame must differ");
}

}  // namespace

RunRenderOptions renderOptions(const NodeParams& p) {
  RunRenderOptions ro;
  ro.camera = p.camera;
  ro.fps = p.render_fps;
  ro.width = p.render_width;
  ro.height = p.render_height;
  return ro;
}

NodeParams readNodeParams(const ros::NodeHandle& pnh) {
  NodeParams p;
  pnh.param<std::string>("scenario", p.scenario, p.scenario);
  pnh.param<std::string>("berm", p.berm, p.berm);
  pnh.param<std::string>("resolution", p.resolution, p.resolution);
  pnh.param<std::string>("load", p.load, p.load);
  // Unset as the parameters spell it (-1, 0), std::nullopt here.
  auto unsettable = [&](RunParam id, std::optional<double>& v) {
    double wire = toNodeValue(id, v);
    pnh.param(runParameter(id).name, wire, wire);
    v = fromNodeValue(id, wire);
  };
  pnh.param("height", p.height, p.height);
  unsettable(RunParam::top_width, p.top_width);
  pnh.param("speed_kmh", p.speed_kmh, p.speed_kmh);
  unsettable(RunParam::angle_deg, p.angle_deg);
  unsettable(RunParam::length, p.length);
  pnh.param<std::string>("berm_file", p.berm_file, p.berm_file);
  pnh.param("max_time", p.max_time, p.max_time);
  pnh.param("max_sim_time_s", p.max_sim_time_s, p.max_sim_time_s);
  pnh.param("max_particles", p.max_particles, p.max_particles);
  pnh.param("h", p.h, p.h);
  pnh.param("iterations", p.iterations, p.iterations);
  pnh.param("active_set", p.active_set, p.active_set);
  pnh.param("threads", p.threads, p.threads);
  int seed = static_cast<int>(p.seed);
  pnh.param("seed", seed, seed);
  checkRunParam(RunParam::seed, seed, Spelling::Node);
  p.seed = static_cast<std::uint64_t>(seed);
  pnh.param("output_rate", p.output_rate, p.output_rate);
  pnh.param("particles_rate", p.particles_rate, p.particles_rate);
  pnh.param("real_time", p.real_time, p.real_time);
  pnh.param("autostart", p.autostart, p.autostart);
  pnh.param("exit_when_done", p.exit_when_done, p.exit_when_done);
  pnh.param("record", p.record, p.record);
  pnh.param<std::string>("bag", p.bag, p.bag);
  pnh.param<std::string>("out_dir", p.out_dir, p.out_dir);
  pnh.param("record_topics", p.record_topics, p.record_topics);
  pnh.param("record_particle_decimation", p.record_particle_decimation, p.record_particle_decimation);
  pnh.param("render", p.render, p.render);
  pnh.param<std::string>("camera", p.camera, p.camera);
  pnh.param("render_fps", p.render_fps, p.render_fps);
  pnh.param("render_width", p.render_width, p.render_width);
  pnh.param("render_height", p.render_height, p.render_height);
  pnh.param<std::string>("world_frame", p.frames.world, p.frames.world);
  pnh.param<std::string>("odom_frame", p.frames.odom, p.frames.odom);
  pnh.param<std::string>("base_frame", p.frames.base, p.frames.base);
  pnh.param("diagnostic_period", p.diagnostic_period, p.diagnostic_period);
  return p;
}

/// The run parameters of the table the node takes, by its checks.
void checkRunParameters(const NodeParams& p) {
  const Spelling n = Spelling::Node;
  checkRunChoice(RunParam::scenario, p.scenario, n);
  checkRunChoice(RunParam::berm, p.berm, n);
  checkRunParam(RunParam::height, p.height, n);
  checkRunParam(RunParam::top_width, p.top_width, n);
  checkRunParam(RunParam::speed_kmh, p.speed_kmh, n);
  checkRunParam(RunParam::angle_deg, p.angle_deg, n);
  checkRunParam(RunParam::length, p.length, n);
  checkRunChoice(RunParam::resolution, p.resolution, n);
  checkRunChoice(RunParam::load, p.load, n);
  checkRunParam(RunParam::max_time, p.max_time, n);
  checkRunParam(RunParam::h, p.h, n);
  checkRunParam(RunParam::iterations, p.iterations, n);
  checkRunParam(RunParam::active_set, p.active_set, n);
  checkRunParam(RunParam::threads, p.threads, n);
  checkRunParam(RunParam::seed, static_cast<double>(p.seed), n);
  if (!p.berm_file.empty()) checkInputFile(RunParam::berm_file, p.berm_file, n);
}

void validateNodeParams(const NodeParams& p) {
  checkRunParameters(p);
  // The bound of the bound: max_time's range.
  require(inRange(RunParam::max_time, p.max_sim_time_s), "~max_sim_time_s must be in " + rangeText(RunParam::max_time));
  require(p.max_particles >= 1, "~max_particles must be at least 1");
  char bound[96];
  std::snprintf(bound, sizeof bound, "~max_time must be in (0, %g] s (~max_sim_time_s)", p.max_sim_time_s);
  require(p.max_time <= p.max_sim_time_s, bound);
  require(p.output_rate > 0.0 && p.output_rate <= 1000.0, "~output_rate must be in (0, 1000] Hz");
  require(p.particles_rate > 0.0 && p.particles_rate <= 100.0, "~particles_rate must be in (0, 100] Hz");
  require(p.record_particle_decimation >= 1, "~record_particle_decimation must be at least 1");
  require(p.diagnostic_period >= 0.1 && p.diagnostic_period <= 60.0, "~diagnostic_period must be in [0.1, 60] s");
  validateFrames(p.frames);
  try {
    validate(renderOptions(p));
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("~camera/~render_fps/~render_width/~render_height: ") + e.what());
  }
}

NodeParams mergeGoal(const NodeParams& base, const berm_sim::RunScenarioGoal& g) {
  NodeParams p = base;
  if (!g.scenario.empty()) p.scenario = g.scenario;
  if (!g.berm.empty()) p.berm = g.berm;
  if (!g.resolution.empty()) p.resolution = g.resolution;
  if (!g.load.empty()) p.load = g.load;
  if (g.has_height) p.height = g.height;
  if (g.has_top_width) p.top_width = fromNodeValue(RunParam::top_width, g.top_width);
  if (g.has_speed_kmh) p.speed_kmh = g.speed_kmh;
  if (g.has_angle_deg) p.angle_deg = fromNodeValue(RunParam::angle_deg, g.angle_deg);
  if (g.has_length) p.length = fromNodeValue(RunParam::length, g.length);
  if (g.has_max_time) p.max_time = g.max_time;
  if (g.has_seed) p.seed = g.seed;
  if (g.has_berm_file) p.berm_file = g.berm_file;
  if (g.has_record) p.record = g.record;
  require(g.bag.empty() || g.bag.find('\0') == std::string::npos, "bag: not a file name");
  p.bag = g.bag;  // a goal's bag is its own ("": the default name)
  try {
    validateNodeParams(p);
    // Bounds before the request is accepted: a refused goal leaves the
    // current run alone.
    checkParticles(p, specFromParams(p));
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("goal: ") + e.what());
  }
  return p;
}

NodeParams mergeServiceRequest(const NodeParams& base, const berm_sim::RunScenario::Request& r) {
  NodeParams p = base;
  if (!r.scenario.empty()) p.scenario = r.scenario;
  if (!r.berm.empty()) p.berm = r.berm;
  if (r.height != 0.0) p.height = r.height;
  if (r.top_width != 0.0) p.top_width = fromNodeValue(RunParam::top_width, r.top_width);
  if (r.speed_kmh != 0.0) p.speed_kmh = r.speed_kmh;
  if (r.angle_deg != 0.0) p.angle_deg = fromNodeValue(RunParam::angle_deg, r.angle_deg);
  if (!r.resolution.empty()) p.resolution = r.resolution;
  if (!r.berm_file.empty()) p.berm_file = r.berm_file;
  if (r.length != 0.0) p.length = r.length;  // 0 keeps the node's: unset cannot be asked
  if (r.max_time != 0.0) p.max_time = r.max_time;
  p.bag.clear();
  validateNodeParams(p);
  checkParticles(p, specFromParams(p));  // a refused request leaves the current run alone
  return p;
}

ScenarioSpec specFromParams(const NodeParams& p) {
  ScenarioSpec s = studyScenarioSpec(parseScenario(p.scenario), p.berm, p.height, p.speed_kmh, p.resolution, p.length);
  if (p.top_width) s.berm.top_width = *p.top_width;
  s.angle_deg = p.angle_deg;
  s.load_state = p.load;
  s.max_time_s = p.max_time;
  s.h = p.h;
  s.iterations = p.iterations;
  s.active_threshold = p.active_set;
  s.threads = p.threads;
  s.seed = p.seed;
  s.berm_file = p.berm_file;
  return s;
}

void checkParticles(const NodeParams& p, const ScenarioSpec& s) {
  const double n = s.berm_file.empty() ? estimatedBermParticles(s)
                                       : static_cast<double>(readBermStateHeader(s.berm_file).particle_count);
  char buf[200];
  std::snprintf(buf, sizeof buf, "the run would have %.0f particles%s, more than ~max_particles (%d)", n,
                s.berm_file.empty() ? " (estimated)" : "", p.max_particles);
  require(n <= p.max_particles, buf);
}

std::string runLabel(const NodeParams& p) {
  return p.scenario + " " + p.berm + " H " + fmtG(p.height) + " m " + fmtG(p.speed_kmh) + " km/h " + p.resolution;
}

}  // namespace berm_sim
