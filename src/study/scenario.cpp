#include "berm_sim/study/scenario.h"
#include "berm_sim/study/run_profile.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "berm_sim/assets/asset_error.h"
#include "berm_sim/assets/berm_file.h"
#include "berm_sim/assets/json_line.h"
#include "berm_sim/assets/materials_config.h"
#include "berm_sim/assets/output_files.h"
#include "berm_sim/assets/psd.h"
#include "berm_sim/core/trimesh.h"
#include "berm_sim/study/package_files.h"
#include "berm_sim/study/psd_sampler.h"
#include "berm_sim/study/truck_scene.h"

namespace berm_sim {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

double approachAngle(const ScenarioSpec& s) {
  return s.angle_deg.value_or(scenarioFacts(s.scenario).default_angle_deg);
}

void validate(const ScenarioSpec& s) {
  const bool skidding = scenarioFacts(s.scenario).approach == Approach::Skidding;
  if (!inRange(RunParam::speed_kmh, s.speed_kmh))
    throw std::invalid_argument("scenario: the speed must be in " + rangeText(RunParam::speed_kmh));
  const double a = approachAngle(s);
  if (!inRange(RunParam::angle_deg, a))
    throw std::invalid_argument("scenario: the approach angle must be in " + rangeText(RunParam::angle_deg));
  if (skidding && !inRange(RunParam::skid_ratio, s.skid_ratio))
    throw std::invalid_argument("scenario: the skid ratio must be in " + rangeText(RunParam::skid_ratio));
  if (!skidding && a < 1.0)
    throw std::invalid_argument("scenario: approach angles below 1 deg are the skidding scenario S4");
  if (!(s.clearance_m >= 0.0 && s.presettle_s >= 0.0 && s.max_time_s > 0.0 && s.output_dt_s > 0.0 && s.h > 0.0))
    throw std::invalid_argument("scenario: clearance, times and the time step must be positive");
  if (s.berm_file.empty()) s.berm.validate();
}

/// World bounding box of the truck's collision shapes.
Aabb truckBounds(const World& w, const Truck& truck) {
  Aabb box;
  for (std::uint32_t b : truck.bodies()) {
    const Body& body = w.body(b);
    for (std::uint32_t si : body.shapes) {
      const Shape& s = w.shapes()[si];
      box.grow(shapeBounds(s, body.pose * s.local));
    }
  }
  return box;
}

/// The largest world x of the truck's geometry below height z_max: what
/// meets a berm of that height first (a dump body's tail above the crest
/// passes over it). Mesh vertices exactly, other shapes by their boxes.
double leadingX(const World& w, const Truck& truck, double z_max) {
  double x = -std::numeric_limits<double>::infinity();
  for (std::uint32_t b : truck.bodies()) {
    const Body& body = w.body(b);
    for (std::uint32_t si : body.shapes) {
      const Shape& s = w.shapes()[si];
      const Pose pose = body.pose * s.local;
      if (s.type == ShapeType::Mesh) {
        for (std::size_t i = 0; i < s.mesh->numVertices(); ++i) {
          const Vec3 p = pose.pos + pose.rot * s.mesh->vertex(i);
          if (p.z() <= z_max) x = std::max(x, p.x());
        }
      } else {
        const Aabb a = shapeBounds(s, pose);
        if (a.lo.z() <= z_max) x = std::max(x, a.hi.x());
      }
    }
  }
  return x;
}

void addPlane(World& w, const Vec3& n, double offset, std::uint16_t material, std::uint32_t mask) {
  Shape s;
  s.type = ShapeType::Plane;
  s.plane.normal = n;
  s.plane.offset = offset;
  s.material = material;
  s.mask = mask;
  w.addShape(0, s);
}

std::string num(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

double yawOf(const Quat& q) {
  const Vec3 x = q * Vec3::UnitX();
  return std::atan2(x.y(), x.x());
}

}  // namespace

BermGeometry backAnalysisBerm() {
  BermGeometry g;
  g.type = "BackAnalysis";
  g.height = 1.8;
  g.top_width = 3.2;
  g.batter_deg = std::atan(1.8 / (0.5 * (9.5 - 3.2))) / kDeg;
  g.length = 30.0;
  g.validate();
  return g;
}

void sideFigures(const ScenarioResult& r, SideFigures& left, SideFigures& right) {
  left = SideFigures();
  right = SideFigures();
  for (const WheelFigures& w : r.criteria.wheels) {
    SideFigures& f = w.name.find("left") != std::string::npos ? left : right;
    f.climb_m = std::max(f.climb_m, w.climb_m);
    f.disp_m = std::max(f.disp_m, w.disp_m);
  }
}

namespace {

/// The generation spec and solver settings of the spec's berm.
void scenarioBermSpec(const ScenarioSpec& spec, BermSpec& bs, World::Settings& gs) {
  bs = BermSpec();
  bs.geometry = spec.berm;
  bs.psd = spec.psd;
  bs.psd_scale = spec.psd_scale;
  bs.seed = spec.seed;
  bs.threads = spec.threads;
  bs.progress = spec.berm_progress;
  gs = World::Settings();
  gs.h = std::min(5e-3, 5e-3 * spec.psd_scale);
  gs.iterations = 50;
  gs.tolerance = 1e-4;
}

/// The spec's berm generated in its mould and relaxed (berm.h), at the spec's
/// PSD and seed, with what a berm file records (the parameters and the names
/// of the generating world's material ids).
BermState generateScenarioBermState(const ScenarioSpec& spec, const MaterialsConfig& mc) {
  BermSpec bs;
  World::Settings gs;
  scenarioBermSpec(spec, bs, gs);
  World gen(gs);
  const BermMaterials gm = setupBermMaterials(gen.materials(), mc);
  generateBerm(bs, gen, gm);
  BermState st;
  st.params = bermParams(bs, gs);
  st.particles = gen.particles();
  st.materials = bermMaterialNames(gen.materials());
  return st;
}

std::string materialsFile(const ScenarioSpec& spec) {
  return spec.materials_file.empty() ? packageFile("config/materials.yaml", "default materials") : spec.materials_file;
}

}  // namespace

std::string resolutionNames() {
  std::string s;
  const std::size_t n = std::size(kResolutionPresets);
  for (std::size_t i = 0; i < n; ++i) s += std::string(i == 0 ? "" : i + 1 == n ? " or " : ", ") + kResolutionPresets[i].name;
  return s;
}

double resolutionPsdScale(const std::string& name) {
  for (const ResolutionPreset& p : kResolutionPresets)
    if (name == p.name) return p.psd_scale;
  throw std::invalid_argument("unknown resolution '" + name + "' (" + resolutionNames() + ")");
}

std::string resolutionLabel(double psd_scale) {
  for (const ResolutionPreset& p : kResolutionPresets)
    if (psd_scale == p.psd_scale) return p.name;
  return "custom";
}

ScenarioSpec studyScenarioSpec(Scenario scenario, const std::string& berm, double height_m,
                               double speed_kmh, const std::string& resolution, std::optional<double> length_m) {
  ScenarioSpec s;
  s.scenario = scenario;
  const std::string type = berm == "tri" ? "Tri" : berm == "tra1" ? "Tra1" : berm == "tra2" ? "Tra2" : "";
  if (type.empty()) throw std::invalid_argument("scenario: unknown berm '" + berm + "' (tri, tra1, tra2)");
  const double psd_scale = resolutionPsdScale(resolution);
  s.berm = bermGeometry(type, height_m, length_m.value_or(scenarioFacts(scenario).default_length_m));
  s.speed_kmh = speed_kmh;
  s.resolution = resolution;
  s.psd_scale = psd_scale;
  const Psd base = loadPsd(packageFile("config/psd/waste_rock.yaml", "default PSD"));
  s.psd = s.psd_scale == 1.0 ? base : scaled(base, s.psd_scale);
  return s;
}

BermParams scenarioBermParams(const ScenarioSpec& spec) {
  BermSpec bs;
  World::Settings gs;
  scenarioBermSpec(spec, bs, gs);
  return bermParams(bs, gs);
}

void checkScenarioBerm(const ScenarioSpec& spec, const std::string& file) {
  const BermStateInfo info = readBermStateHeader(file);
  const std::string diff = bermParamsDifferences(info.params, scenarioBermParams(spec));
  if (!diff.empty())
    throw AssetError(file, "header",
                     "was generated with other parameters than this build generates the berm with (" + diff +
                         "); its runs would not be comparable with new ones: sweep into a new folder, or delete "
                         "the berm file and the runs made on it");
}

double estimatedBermParticles(const ScenarioSpec& spec) {
  validate(spec);
  BermSpec bs;
  World::Settings gs;
  scenarioBermSpec(spec, bs, gs);
  bs.geometry.validate();
  const double solid = bs.geometry.crossSection() * bs.geometry.length * bs.packing_guess;
  return solid / numberMeanVolume(bs.psd);
}

std::size_t generateScenarioBerm(const ScenarioSpec& spec, const std::string& file) {
  validate(spec);
  if (!spec.berm_file.empty()) throw std::invalid_argument("scenario: generateScenarioBerm needs a spec without a berm file");
  const BermState st = generateScenarioBermState(spec, loadMaterials(materialsFile(spec)));
  saveBermState(file, st);
  return st.particles.size();
}

BermEndLimits bermEndLimits(double start_lo_y, double start_hi_y, double length_m) {
  // [m]: a head-on truck on a berm hardly longer than it is wide yaws a
  // little as it ploughs; 1 m is a yaw of about 8 deg for a 15 m truck.
  const double slack = 1.0;
  BermEndLimits l;
  l.y_lo = std::min(0.0, start_lo_y) - slack;
  l.y_hi = std::max(length_m, start_hi_y) + slack;
  return l;
}

bool beyondBermEnd(const BermEndLimits& l, double lo_y, double hi_y) { return lo_y < l.y_lo || hi_y > l.y_hi; }

struct ScenarioRun::Impl {
  ScenarioSpec spec;
  std::chrono::steady_clock::time_point wall0;
  ScenarioResult res;
  std::unique_ptr<World> world;
  std::unique_ptr<Truck> truck;
  RobotModel model;
  BermGeometry geometry;
  std::vector<std::uint32_t> tyres;
  std::vector<bool> touched_since;  // a berm contact since the last sample
  std::vector<bool> touching;       // a berm contact in the last step
  Vec3 start = Vec3::Zero();
  double t0 = 0.0, next_out = 0.0, slow_since = -1.0, clear_x = 0.0;
  double sweeps_sum = 0.0;
  double threads_sum = 0.0;
  double batches_swept = 0.0, batches_skipped = 0.0;  // main stage, summed
  BermEndLimits end_limits;  // beyond them the run ends as "berm_end"
  bool ended = false;
  /// Records an output sample when one is due.
  void sample();
  /// Sets end_limits from the berm and the placed truck.
  void setBermEndLimits();
  /// The truck's bounds reach beyond a berm end (end_y_lo, end_y_hi).
  bool atBermEnd() const;
};

void ScenarioRun::Impl::setBermEndLimits() {
  const Aabb box = truckBounds(*world, *truck);
  end_limits = bermEndLimits(box.lo.y(), box.hi.y(), geometry.length);
}

bool ScenarioRun::Impl::atBermEnd() const {
  const Aabb box = truckBounds(*world, *truck);
  return beyondBermEnd(end_limits, box.lo.y(), box.hi.y());
}

namespace {

/// The run's world: the spec's solver, threads, sleeping and impact settings.
World::Settings runWorldSettings(const ScenarioSpec& spec) {
  World::Settings ws;
  ws.h = spec.h;
  ws.iterations = spec.iterations;
  ws.tolerance = spec.tolerance;
  ws.threads = spec.threads;
  ws.adaptive_threads = spec.adaptive_threads;
  ws.solver = "hybrid";
  ws.sleep_speed = spec.sleep_speed;
  ws.active_threshold = spec.active_threshold;
  ws.impact_holds_compliant = spec.impact_holds_compliant;
  if (spec.impact_velocity >= 0.0) ws.impact_velocity = spec.impact_velocity;
  if (spec.impact_substages >= 1) ws.impact_substages = spec.impact_substages;
  ws.impact_onset_only = spec.impact_onset_only;
  ws.sleep_steps = std::max(1, static_cast<int>(std::lround(0.05 / spec.h)));  // 50 ms still
  return ws;
}

}  // namespace

ScenarioRun::ScenarioRun(const ScenarioSpec& spec_in) : d_(std::make_unique<Impl>()) {
  Impl& I = *d_;
  I.wall0 = std::chrono::steady_clock::now();
  validate(spec_in);
  I.spec = spec_in;
  const ScenarioSpec& spec = I.spec;
  ScenarioResult& res = I.res;
  res.scenario = spec.scenario;
  res.speed_kmh = spec.speed_kmh;
  const Approach approach = scenarioFacts(spec.scenario).approach;
  res.angle_deg = approachAngle(spec);
  res.skid_ratio = approach == Approach::Skidding ? spec.skid_ratio : 0.0;
  res.resolution = spec.resolution;
  res.h_s = spec.h;
  res.iterations = spec.iterations;
  res.active_threshold = spec.active_threshold;
  res.impact_joints = spec.impact_holds_compliant ? "held" : "free";
  res.impacts = spec.impact_onset_only ? "onset" : "all";
  res.psd_scale = spec.psd_scale;

  // --- 1. the truck settles alone ---
  TruckSceneOptions so;
  so.config_file = spec.truck_config;
  so.truck.load_state = spec.load_state;
  so.truck.gear_engaged = 0;
  so.truck.brake_torque = 0.0;
  so.truck.drive_torque = 0.0;
  so.world = truckWorldSettings();
  TruckScene ts = makeTruckScene(so);
  while (ts.world->time() < spec.presettle_s - 1e-12) ts.world->step();
  std::vector<Pose> settled;
  for (std::uint32_t b : ts.truck.bodies()) settled.push_back(ts.world->body(b).pose);

  // --- 2. berm and terrain ---
  I.world = std::make_unique<World>(runWorldSettings(spec));
  World& world = *I.world;
  const MaterialsConfig mc = loadMaterials(materialsFile(spec));
  const BermMaterials bm = setupBermMaterials(world.materials(), mc);
  {
    // The tyres' rolling resistance is the truck's (config/truck.yaml,
    // terrain_contact.rolling_resistance), whatever the materials file says.
    MaterialTable& mt = world.materials();
    ContactMaterial tt = mt.pair(mt.id("tyre"), bm.terrain);
    tt.rolling = ts.config.terrain_rolling_resistance;
    mt.setPair(mt.id("tyre"), bm.terrain, tt);
  }
  BermGeometry& g = I.geometry;
  g = spec.berm;
  if (!spec.berm_file.empty()) {
    BermState st = loadBermState(spec.berm_file);
    // The file's material ids to this run's, by name (issue #30).
    mapBermMaterials(st, world.materials(), spec.berm_file);
    g.type = st.params.geometry;
    g.height = st.params.height_m;
    g.top_width = st.params.top_width_m;
    g.batter_deg = st.params.batter_deg;
    g.length = st.params.length_m;
    g.validate();
    res.psd_scale = st.params.psd_scale;
    res.resolution = resolutionLabel(st.params.psd_scale);
    world.particles() = std::move(st.particles);
  } else {
    BermState st = generateScenarioBermState(spec, mc);
    mapBermMaterials(st, world.materials(), "the generated berm");  // same names; ids by name all the same
    if (!spec.save_berm_file.empty()) saveBermState(spec.save_berm_file, st);
    world.particles() = std::move(st.particles);
  }
  // Sorted along the berm: each solver thread gets a block of the berm of
  // its own (particles.h).
  world.particles().permute(longestAxisOrder(world.particles()));
  res.berm = g.type;
  res.height_m = g.height;
  res.top_width_m = g.top_width;
  res.length_m = g.length;
  res.base_width_m = g.baseWidth();
  res.particles = world.particles().size();
  addPlane(world, Vec3::UnitZ(), 0.0, bm.terrain, 0xffffffffu);
  // End walls hold the particles only (mask: group 1, the particles').
  addPlane(world, Vec3::UnitY(), 0.0, bm.mould, 1u);
  addPlane(world, -Vec3::UnitY(), -g.length, bm.mould, 1u);
  res.lines = criteriaLines(g, spec.scenario, spec.c1_override);

  // --- 3. place the settled truck ---
  TruckOptions to = so.truck;
  to.tyre_material = world.materials().id("tyre");
  to.steel_material = world.materials().id("steel");
  I.truck = std::make_unique<Truck>(Truck::build(world, ts.model, ts.config, to));
  Truck& truck = *I.truck;
  I.model = ts.model;
  const double beta = res.angle_deg * kDeg;
  const Vec3 travel(std::sin(beta), std::cos(beta), 0.0);
  const bool reversing = approach == Approach::Reversing;
  const double yaw = std::atan2(travel.y(), travel.x()) + (reversing ? kPi : 0.0);
  Pose place;
  place.rot = Quat(Eigen::AngleAxisd(yaw, Vec3::UnitZ()));
  for (std::size_t i = 0; i < settled.size(); ++i) world.body(truck.bodies()[i]).pose = place * settled[i];
  const Aabb box = truckBounds(world, truck);
  double y_target = 0.5 * g.length;
  if (approach != Approach::Skidding && res.angle_deg < 90.0)
    y_target -= (spec.clearance_m + 0.5 * g.baseWidth()) / std::tan(beta);
  const double lead = leadingX(world, truck, g.height);
  const Vec3 shift(-0.5 * g.baseWidth() - spec.clearance_m - lead, y_target - 0.5 * (box.lo.y() + box.hi.y()), 0.0);
  for (std::uint32_t b : truck.bodies()) world.body(b).pose.pos += shift;
  const double y_lo = box.lo.y() + shift.y(), y_hi = box.hi.y() + shift.y();
  if (y_lo < 0.0 || y_hi > g.length)
    std::fprintf(stderr, "berm_sim: warning: the truck starts beyond the berm's ends (y %.1f ... %.1f m, berm 0 ... %.1f m)\n",
                 y_lo, y_hi, g.length);

  // --- 4. approach velocity ---
  const double v = spec.speed_kmh / 3.6;
  double forward = reversing ? -v : v;
  if (approach == Approach::Skidding) forward = v * std::sqrt(1.0 - spec.skid_ratio * spec.skid_ratio);
  truck.setSpeed(world, forward);
  if (approach == Approach::Skidding) {
    const Vec3 lateral = spec.skid_ratio * v * Vec3::UnitX();
    for (std::uint32_t b : truck.bodies()) {
      Body& body = world.body(b);
      if (!body.shaft) body.v += lateral;
    }
  }
  // --- run ---
  std::vector<std::uint32_t>& tyres = I.tyres;
  tyres = truck.frontTyres();
  tyres.insert(tyres.end(), truck.rearTyres().begin(), truck.rearTyres().end());
  res.wheels.resize(tyres.size());
  for (std::size_t k = 0; k < tyres.size(); ++k) {
    res.wheels[k].name = truck.linkOfBody(tyres[k]);
  }
  I.start = world.body(truck.chassis()).pose.pos;
  I.touched_since.assign(tyres.size(), false);
  I.touching.assign(tyres.size(), false);
  I.t0 = world.time();
  res.end_reason = "time_limit";
  I.clear_x = 0.5 * g.baseWidth();
  I.setBermEndLimits();
  I.sample();
  res.wall_setup_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - I.wall0).count();
}

ScenarioRun::~ScenarioRun() = default;

void ScenarioRun::Impl::sample() {
  const double t = world->time() - t0;
  if (t < next_out - 1e-12) return;
  double max_x = -1e300;
  for (std::size_t k = 0; k < tyres.size(); ++k) {
    const Body& b = world->body(tyres[k]);
    WheelSample s;
    s.t = t;
    s.centre = b.pose.pos;
    s.velocity = b.v;
    s.berm_contact = touched_since[k];
    touched_since[k] = false;
    res.wheels[k].samples.push_back(s);
    max_x = std::max(max_x, s.centre.x());
  }
  const Body& c = world->body(truck->chassis());
  res.chassis.push_back({t, c.pose, c.v});
  if (spec.progress) spec.progress(t, c.v.norm(), max_x);
  next_out += spec.output_dt_s;
}

bool ScenarioRun::step() {
  Impl& I = *d_;
  if (I.ended) return false;
  World& world = *I.world;
  ScenarioResult& res = I.res;
  const ScenarioSpec& spec = I.spec;
  if (world.time() - I.t0 >= spec.max_time_s - 1e-12) {
    I.ended = true;
    return false;
  }
  if (spec.sleep_speed > 0.0) {
    // Rock near the truck stays awake; the rest may sleep.
    Aabb wake = truckBounds(world, *I.truck);
    wake.lo.array() -= spec.wake_margin_m;
    wake.hi.array() += spec.wake_margin_m;
    world.setWakeRegions({wake});
  }
  const auto w0 = std::chrono::steady_clock::now();
  world.step();
  ++res.steps;
  const StepStats& ss = world.stats();
  res.stages += ss.stages;
  I.sweeps_sum += ss.solve.iterations;
  I.threads_sum += ss.threads;
  I.batches_swept += double(ss.solve.batches_swept);
  I.batches_skipped += double(ss.solve.batches_skipped);
  const std::uint32_t np = static_cast<std::uint32_t>(world.particles().size());
  std::fill(I.touching.begin(), I.touching.end(), false);
  for (const BodyContact& bc : world.bodyContacts()) {
    const bool a_p = bc.a < np, b_p = bc.b < np;
    if (a_p == b_p) continue;
    const std::uint32_t body = (a_p ? bc.b : bc.a) - np;
    for (std::size_t k = 0; k < I.tyres.size(); ++k) {
      if (I.tyres[k] != body) continue;
      I.touched_since[k] = true;
      I.touching[k] = true;
      if (res.first_contact_t < 0.0) res.first_contact_t = world.time() - I.t0;
    }
  }
  res.max_penetration_m = std::max(res.max_penetration_m, world.stats().max_penetration);
  if (const MemoryUse mu = world.memoryUse(); mu.total() > res.memory_peak.total()) res.memory_peak = mu;
  // Arrested: the chassis no longer approaches (+x) faster than the stop
  // speed, whether at rest or pushed back by the berm (the tyre and rock
  // contacts are elastic: a slow truck bounces back and rolls away).
  const double approach = world.body(I.truck->chassis()).v.x();
  const double tn = world.time() - I.t0;
  if (approach < spec.stop_speed_m_s) {
    if (I.slow_since < 0.0) I.slow_since = tn;
    if (tn - I.slow_since >= spec.stop_hold_s) {
      res.stopped = true;
      res.end_reason = "stopped";
      I.ended = true;
    }
  } else {
    I.slow_since = -1.0;
  }
  double min_x = 1e300;
  for (std::uint32_t tb : I.tyres) min_x = std::min(min_x, world.body(tb).pose.pos.x());
  if (!I.ended && min_x > I.clear_x + 2.5) {
    res.end_reason = "passed";
    I.ended = true;
  }
  // A truck that rides along the berm to one of its ends meets rock held by
  // the end wall (a boundary the study's berm does not have): what follows
  // says nothing about the berm, so the run ends there (docs/fidelity.md,
  // "S3, beta 10 deg").
  if (!I.ended && I.atBermEnd()) {
    res.end_reason = "berm_end";
    I.ended = true;
  }
  if (!I.ended) I.sample();
  if (std::find(I.touching.begin(), I.touching.end(), true) != I.touching.end())
    res.max_residual_impact = std::max(res.max_residual_impact, ss.solve.residual);
  res.wall_output_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count() -
                       ss.wall_total_s;
  return !I.ended;
}

bool ScenarioRun::ended() const { return d_->ended; }
double ScenarioRun::time() const { return d_->world->time() - d_->t0; }
const ScenarioSpec& ScenarioRun::spec() const { return d_->spec; }
const World& ScenarioRun::world() const { return *d_->world; }
World& ScenarioRun::world() { return *d_->world; }
const Truck& ScenarioRun::truck() const { return *d_->truck; }
Truck& ScenarioRun::truck() { return *d_->truck; }
const RobotModel& ScenarioRun::model() const { return d_->model; }
const std::vector<std::uint32_t>& ScenarioRun::tyres() const { return d_->tyres; }
const std::vector<bool>& ScenarioRun::tyreContacts() const { return d_->touching; }
const BermGeometry& ScenarioRun::geometry() const { return d_->geometry; }
const ScenarioResult& ScenarioRun::partial() const { return d_->res; }

ScenarioResult ScenarioRun::finish() {
  Impl& I = *d_;
  I.ended = true;
  ScenarioResult res = I.res;
  if (res.steps > 0) res.mean_sweeps = I.sweeps_sum / static_cast<double>(res.steps);
  if (res.steps > 0) res.mean_threads = I.threads_sum / static_cast<double>(res.steps);
  if (I.batches_swept + I.batches_skipped > 0.0)
    res.active_batch_share = I.batches_swept / (I.batches_swept + I.batches_skipped);
  const World& world = *I.world;
  res.max_threads = std::max(1, world.settings().threads);
  // Last sample at the end.
  for (std::size_t k = 0; k < I.tyres.size(); ++k) {
    WheelSample s;
    s.t = world.time() - I.t0;
    s.centre = world.body(I.tyres[k]).pose.pos;
    s.velocity = world.body(I.tyres[k]).v;
    s.berm_contact = I.touched_since[k];
    if (res.wheels[k].samples.back().t < s.t) res.wheels[k].samples.push_back(s);
  }
  res.criteria = evaluateCriteria(res.wheels, res.lines);
  const Body& c = world.body(I.truck->chassis());
  res.final_pose = c.pose;
  res.stop_time_s = world.time() - I.t0;
  res.stopping_distance_m = Vec3(c.pose.pos - I.start).head<2>().norm();
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - I.wall0).count();
  return res;
}

ScenarioResult runScenario(const ScenarioSpec& spec) {
  ScenarioRun run(spec);
  while (run.step()) {
  }
  return run.finish();
}

namespace {

/// A result.json number: 6 significant digits (null when not finite).
Json sig(double v) { return jsonSig(v, 6); }

Json wheelsJson(const CriteriaResult& c) {
  Json wheels = Json::array();
  for (const WheelFigures& w : c.wheels) {
    Json j;
    j["name"] = w.name;
    j["touched"] = w.touched;
    j["first_contact_t_s"] = sig(w.touched ? w.first_contact_t : NAN);
    j["max_x_m"] = sig(w.max_x_m);
    j["disp_m"] = sig(w.disp_m);
    j["climb_m"] = sig(w.climb_m);
    wheels.push_back(std::move(j));
  }
  return wheels;
}

}  // namespace

std::string scenarioJson(const ScenarioResult& r) {
  const CriteriaResult& c = r.criteria;
  Json j;
  j["scenario"] = scenarioName(r.scenario);
  j["berm"] = r.berm;
  j["height_m"] = sig(r.height_m);
  j["top_width_m"] = sig(r.top_width_m);
  j["length_m"] = sig(r.length_m);
  j["base_width_m"] = sig(r.base_width_m);
  j["speed_kmh"] = sig(r.speed_kmh);
  j["angle_deg"] = sig(r.angle_deg);
  j["skid_ratio"] = sig(r.skid_ratio);
  j["resolution"] = r.resolution;
  j["psd_scale"] = sig(r.psd_scale);
  j["h_s"] = sig(r.h_s);
  j["iterations"] = r.iterations;
  j["active_set"] = sig(r.active_threshold);
  j["impact_joints"] = r.impact_joints;
  j["impacts"] = r.impacts;
  j["particles"] = r.particles;
  j["stopped"] = r.stopped;
  j["end_reason"] = r.end_reason;
  j["passed_c1"] = c.passed_c1;
  j["passed_c2"] = r.lines.c2_applies ? Json(c.passed_c2) : Json(nullptr);
  j["c1_x_m"] = sig(r.lines.c1_x);
  j["c2_x_m"] = sig(r.lines.c2_x);
  j["max_wheel_x_m"] = sig(c.max_wheel_x_m);
  j["max_wheel_pos_m"] = sig(c.max_wheel_pos_m);
  j["max_climb_m"] = sig(c.max_climb_m);
  j["first_contact_t_s"] = sig(r.first_contact_t);
  j["stop_time_s"] = sig(r.stop_time_s);
  j["stopping_distance_m"] = sig(r.stopping_distance_m);
  j["final_pose"] = Json{{"x_m", sig(r.final_pose.pos.x())},
                         {"y_m", sig(r.final_pose.pos.y())},
                         {"z_m", sig(r.final_pose.pos.z())},
                         {"yaw_deg", sig(yawOf(r.final_pose.rot) / kDeg)}};
  j["max_penetration_m"] = sig(r.max_penetration_m);
  j["steps"] = r.steps;
  j["wheels"] = wheelsJson(c);
  j["mean_sweeps"] = sig(r.mean_sweeps);
  j["max_residual_during_impact"] = sig(r.max_residual_impact);
  j["profile"] = profileJson(r);
  j["wall_s"] = sig(r.wall_s);
  return jsonLine(j);
}

void writeScenarioCsv(const std::string& file, const ScenarioResult& r) {
  std::ostringstream f;
  f << "t_s";
  for (const WheelTrack& w : r.wheels)
    for (const char* k : {"x", "y", "z", "vx", "vy", "vz", "contact"}) f << "," << w.name << "_" << k;
  f << ",chassis_x,chassis_y,chassis_z,chassis_yaw_deg,chassis_speed_m_s\n";
  const std::size_t n = r.chassis.size();
  for (std::size_t i = 0; i < n; ++i) {
    f << num(r.chassis[i].t);
    for (const WheelTrack& w : r.wheels) {
      if (i < w.samples.size()) {
        const WheelSample& s = w.samples[i];
        f << "," << num(s.centre.x()) << "," << num(s.centre.y()) << "," << num(s.centre.z()) << ","
          << num(s.velocity.x()) << "," << num(s.velocity.y()) << "," << num(s.velocity.z()) << ","
          << (s.berm_contact ? 1 : 0);
      } else {
        f << ",,,,,,,";
      }
    }
    const ChassisSample& c = r.chassis[i];
    f << "," << num(c.pose.pos.x()) << "," << num(c.pose.pos.y()) << "," << num(c.pose.pos.z()) << ","
      << num(yawOf(c.pose.rot) / kDeg) << "," << num(c.v.norm()) << "\n";
  }
  writeFileAtomically(file, f.str());
}

void writeScenarioOutputs(const std::string& dir, const ScenarioResult& r) {
  makeDirectories(dir);
  writeScenarioCsv(dir + "/timeseries.csv", r);
  writeFileAtomically(dir + "/result.json", scenarioJson(r) + "\n");
}

}  // namespace berm_sim
