#include "berm_sim/study/tilt_box.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "berm_sim/study/mould_fill.h"
#include "berm_sim/study/psd_sampler.h"

namespace berm_sim {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

struct RigMaterials {
  std::uint16_t rock = 0, box = 0;
};

RigMaterials setupRigMaterials(const TiltBoxSpec& spec, MaterialTable& table) {
  auto has = [&](const char* n) {
    return std::find(spec.materials.names.begin(), spec.materials.names.end(), n) != spec.materials.names.end();
  };
  if (!has("rock") || !has("terrain"))
    throw std::invalid_argument("tilt box: materials config " + spec.materials.file +
                                " must name 'rock' and 'terrain'");
  applyMaterials(spec.materials, table);
  RigMaterials m;
  m.rock = table.id("rock");
  m.box = table.id("terrain");
  ContactMaterial rr = table.pair(m.rock, m.rock);
  rr.friction = spec.mu_s;
  rr.rolling = spec.mu_r;
  table.setPair(m.rock, m.rock, rr);
  return m;
}

/// Adds a box shape (half extents `he`, centre `c` in the body frame).
void addBox(World& w, std::uint32_t body, const Vec3& he, const Vec3& c, std::uint16_t material) {
  Shape s;
  s.type = ShapeType::Box;
  s.half_extents = he;
  s.local.pos = c;
  s.material = material;
  w.addShape(body, s);
}

/// Tilt angle of the lower compartment: rotation about +y, read from where
/// its x axis points.
double tiltAngleDeg(const Body& lower) {
  const Vec3 ex = lower.pose.rot * Vec3::UnitX();
  return std::atan2(-ex.z(), ex.x()) / kDeg;
}

/// The spec's bounds; std::invalid_argument naming the first one broken.
void validateSpec(const TiltBoxSpec& spec) {
  if (!(spec.inside > 0.0 && spec.compartment_height > 0.0 && spec.wall > 0.0))
    throw std::invalid_argument("tilt box: inside width, compartment height and wall thickness must be > 0");
  if (!(spec.mu_s >= 0.0 && spec.mu_r >= 0.0)) throw std::invalid_argument("tilt box: mu_s and mu_r must be >= 0");
  if (!(spec.tilt_rate_deg_s > 0.0)) throw std::invalid_argument("tilt box: the tilt rate must be > 0");
  if (!(spec.start_deg >= 0.0 && spec.start_deg < spec.max_tilt_deg && spec.max_tilt_deg < 90.0))
    throw std::invalid_argument("tilt box: need 0 <= start angle < max tilt < 90 deg");
  if (!(spec.slide_threshold_m > 0.0 && spec.onset_threshold_m > 0.0))
    throw std::invalid_argument("tilt box: slide thresholds must be > 0");
  if (!(spec.h > 0.0) || spec.iterations < 1 || spec.threads < 1)
    throw std::invalid_argument("tilt box: bad solver settings");
  if (!(spec.slip_window_s == 0.0 || (spec.slip_window_s >= spec.h && spec.slip_window_s <= 10.0)))
    throw std::invalid_argument("tilt box: the slip window must be 0 (the total slide) or from one time step to 10 s");
  if (spec.psd.d.size() < 2 || !(spec.psd.density > 0.0)) throw std::invalid_argument("tilt box: bad PSD");
}

/// The rig's dimensions: both compartments L x L inside and ch high, walls
/// t thick; the interface at zi = ch, the top of the upper one at 2 ch.
struct RigSize {
  double L, hl, ch, t, zi, top;
  explicit RigSize(const TiltBoxSpec& spec)
      : L(spec.inside), hl(0.5 * L), ch(spec.compartment_height), t(spec.wall), zi(ch), top(2.0 * ch) {}
  double insideVolume() const { return L * L * top; }
};

/// The rig's world ids.
struct Rig {
  std::uint32_t lower = 0, upper = 0, carriage = 0;  // bodies
  std::uint32_t slide = 0, lift = 0;                 // joints: the guide's two prismatic joints
};

World::Settings rigSettings(const TiltBoxSpec& spec) {
  World::Settings settings;
  settings.h = spec.h;
  settings.iterations = spec.iterations;
  settings.tolerance = spec.tolerance;
  settings.threads = spec.threads;
  settings.solver = "hybrid";
  settings.impact_onset_only = spec.impact_onset_only;
  return settings;
}

/// The diameters filling both compartments at the guessed packing; records
/// the smallest and largest, which must fit a compartment.
std::vector<double> sampleRigDiameters(const TiltBoxSpec& spec, const RigSize& rs, TiltBoxResult& res) {
  std::vector<double> diam = sampleDiametersForVolume(spec.psd, rs.insideVolume() * spec.packing_guess, spec.seed);
  if (diam.empty()) throw std::invalid_argument("tilt box: no particles sampled");
  res.d_min_m = *std::min_element(diam.begin(), diam.end());
  res.d_max_m = *std::max_element(diam.begin(), diam.end());
  if (res.d_max_m >= rs.ch) throw std::invalid_argument("tilt box: the largest particle does not fit a compartment");
  return diam;
}

/// Step 1: the particles poured into a box of planes as high as both
/// compartments (mould_fill.h). Returns the fill's steps.
std::uint64_t fillRig(World& world, const World::Settings& settings, const TiltBoxSpec& spec, const RigSize& rs,
                      const RigMaterials& mats, const std::vector<double>& diam, double ke_threshold,
                      TiltBoxResult& res) {
  const double hl = rs.hl;
  MouldSpec ms;
  const Vec3 n[5] = {Vec3::UnitZ(), Vec3::UnitX(), -Vec3::UnitX(), Vec3::UnitY(), -Vec3::UnitY()};
  const double off[5] = {0.0, -hl, -hl, -hl, -hl};
  for (int i = 0; i < 5; ++i) ms.planes.push_back(PlaneGeom{n[i], off[i]});
  ms.box_lo = Vec3(-hl, -hl, 0.0);
  ms.box_hi = Vec3(hl, hl, rs.top);
  ms.trim_z = rs.top;
  ms.add_shapes = [&](World& w) {
    for (int i = 0; i < 5; ++i) {
      Shape s;
      s.type = ShapeType::Plane;
      s.plane = ms.planes[i];
      s.material = mats.box;
      w.addShape(0, s);
    }
  };
  ms.density = spec.psd.density;
  ms.material = mats.rock;
  ms.seed = spec.seed;
  ms.ke_threshold_j = ke_threshold;
  ms.progress = spec.fill_progress;
  if (spec.progress) spec.progress("fill", 0.0, 0.0, StepStats());
  MouldFillReport fr;
  world.particles() = fillMould(ms, diam, settings, world.materials(), fr);
  res.unplaced = fr.unplaced;
  res.fill_s = fr.fill_s;
  res.steps += fr.steps;
  return fr.steps;
}

/// The lower compartment: kinematic, its frame at the centre of the
/// interface; a floor and four walls.
std::uint32_t addLowerCompartment(World& world, const RigSize& rs, const RigMaterials& mats) {
  const double hl = rs.hl, ch = rs.ch, t = rs.t, zi = rs.zi;
  Body lower;
  lower.name = "tilt_box_lower";
  lower.motion = MotionType::Kinematic;
  lower.gravity = false;
  lower.pose.pos = Vec3(0.0, 0.0, zi);
  const std::uint32_t lo_id = world.addBody(lower);
  addBox(world, lo_id, Vec3(hl + t, hl + t, 0.5 * t), Vec3(0, 0, -zi - 0.5 * t), mats.box);  // floor
  for (int s = -1; s <= 1; s += 2) {
    addBox(world, lo_id, Vec3(0.5 * t, hl + t, 0.5 * ch), Vec3(s * (hl + 0.5 * t), 0, -0.5 * ch), mats.box);
    addBox(world, lo_id, Vec3(hl, 0.5 * t, 0.5 * ch), Vec3(0, s * (hl + 0.5 * t), -0.5 * ch), mats.box);
  }
  return lo_id;
}

/// The upper frame: four walls, no floor; centre of mass at mid-height, its
/// mass and inertia from the walls at the frame density.
std::uint32_t addUpperFrame(World& world, const TiltBoxSpec& spec, const RigSize& rs, const RigMaterials& mats,
                            TiltBoxResult& res) {
  const double hl = rs.hl, ch = rs.ch, t = rs.t;
  struct Wall {
    Vec3 he, c;
  };
  std::vector<Wall> walls;
  for (int s = -1; s <= 1; s += 2) {
    walls.push_back({Vec3(0.5 * t, hl + t, 0.5 * ch), Vec3(s * (hl + 0.5 * t), 0, 0)});
    walls.push_back({Vec3(hl, 0.5 * t, 0.5 * ch), Vec3(0, s * (hl + 0.5 * t), 0)});
  }
  Body upper;
  upper.name = "tilt_box_upper";
  upper.mass = 0.0;
  upper.inertia.setZero();
  for (const Wall& w : walls) {
    const double m = spec.frame_density * 8.0 * w.he.prod();
    upper.mass += m;
    upper.inertia += boxInertia(m, w.he) + m * (w.c.squaredNorm() * Mat3::Identity() - w.c * w.c.transpose());
  }
  if (!(upper.mass > 0.0)) throw std::invalid_argument("tilt box: the frame density must be > 0");
  res.frame_mass_kg = upper.mass;
  upper.pose.pos = Vec3(0.0, 0.0, rs.zi + 0.5 * ch);
  const std::uint32_t up_id = world.addBody(upper);
  for (const Wall& w : walls) addBox(world, up_id, w.he, w.c, mats.box);
  return up_id;
}

/// The guide: the frame slides along the rig's x (downhill) and may rise
/// off its seat (the shear zone dilates) but not sink below it; it does not
/// turn. A light carriage (no shapes) carries the two prismatic joints.
void addGuide(World& world, const RigSize& rs, double frame_mass, Rig& rig) {
  Body carriage;
  carriage.name = "tilt_box_carriage";
  carriage.mass = 1e-3 * frame_mass;
  carriage.inertia = sphereInertia(carriage.mass, 0.1);
  carriage.gravity = false;
  carriage.pose.pos = Vec3(0.0, 0.0, rs.zi);
  rig.carriage = world.addBody(carriage);
  Joint slide;
  slide.name = "tilt_box_slide";
  slide.type = JointType::Prismatic;
  slide.body_a = rig.lower;
  slide.body_b = rig.carriage;
  const Quat z_to_x(Eigen::AngleAxisd(0.5 * kPi, Vec3::UnitY()));
  slide.frame_a.rot = z_to_x;
  slide.frame_b.rot = z_to_x;
  rig.slide = world.addJoint(slide);
  Joint lift;
  lift.name = "tilt_box_lift";
  lift.type = JointType::Prismatic;
  lift.body_a = rig.carriage;
  lift.body_b = rig.upper;
  lift.frame_b.pos = Vec3(0.0, 0.0, -0.5 * rs.ch);
  lift.limit.enabled = true;
  lift.limit.lower = 0.0;
  rig.lift = world.addJoint(lift);
}

/// Step 2: the rig around the particles.
Rig buildRig(World& world, const TiltBoxSpec& spec, const RigSize& rs, const RigMaterials& mats, TiltBoxResult& res) {
  Rig rig;
  rig.lower = addLowerCompartment(world, rs, mats);
  rig.upper = addUpperFrame(world, spec, rs, mats, res);
  addGuide(world, rs, res.frame_mass_kg, rig);
  return rig;
}

/// Sets the rig to the start angle: rig and particles turn about the pivot.
void turnToStart(World& world, const Rig& rig, double start_deg) {
  if (!(start_deg > 0.0)) return;
  const Quat q(Eigen::AngleAxisd(start_deg * kDeg, Vec3::UnitY()));
  const Vec3 pivot = world.body(rig.lower).pose.pos;
  world.body(rig.lower).pose.rot = q;
  for (std::uint32_t b : {rig.upper, rig.carriage}) {
    Body& u = world.body(b);
    u.pose.pos = pivot + q * (u.pose.pos - pivot);
    u.pose.rot = q;
  }
  Particles& p = world.particles();
  for (std::size_t i = 0; i < p.size(); ++i) p.x[i] = pivot + q * (p.x[i] - pivot);
}

/// The particles' count, mass and packing fraction in both compartments.
void recordPacking(const Particles& p, const TiltBoxSpec& spec, const RigSize& rs, TiltBoxResult& res) {
  res.particles = p.size();
  double solid = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double v = 4.0 / 3.0 * kPi * std::pow(p.radius[i], 3);
    solid += v;
    res.rock_mass_kg += v * spec.psd.density;
  }
  res.packing_fraction = solid / rs.insideVolume();
}

/// Step 3: the rest, with progress reports (it takes a while at PSD x 0.1,
/// ~90,000 particles); then the particles above the interface are counted.
void restRig(World& world, const Rig& rig, const TiltBoxSpec& spec, double ke_threshold, TiltBoxResult& res) {
  if (spec.progress) spec.progress("rest", spec.start_deg, 0.0, world.stats());
  double next_rest_report = spec.progress_interval_s;
  res.rest_s = settleWorld(world, ke_threshold, spec.rest_min_s, spec.rest_max_s, [&](double settled_s) {
    if (!spec.progress || settled_s + 1e-12 < next_rest_report) return;
    next_rest_report += spec.progress_interval_s;
    spec.progress("rest", spec.start_deg, settled_s, world.stats());
  });
  const Particles& p = world.particles();
  const Body& lb = world.body(rig.lower);
  for (std::size_t i = 0; i < p.size(); ++i)
    if ((lb.pose.rot.conjugate() * (p.x[i] - lb.pose.pos)).z() > 0.0) ++res.particles_upper;
}

/// Step 4: tilts at the constant rate until the frame slides off (the slide
/// passes the threshold, in all or within the slip window) or the angle
/// reaches max_tilt_deg.
void tiltRig(World& world, const Rig& rig, const TiltBoxSpec& spec, TiltBoxResult& res) {
  auto slideOf = [&]() {
    return jointPosition(world.joints()[rig.slide], world.body(rig.lower).pose, world.body(rig.carriage).pose);
  };
  auto liftOf = [&]() {
    return jointPosition(world.joints()[rig.lift], world.body(rig.carriage).pose, world.body(rig.upper).pose);
  };
  const double slide0 = slideOf();

  const double omega = spec.tilt_rate_deg_s * kDeg;
  world.body(rig.lower).w = Vec3(0.0, omega, 0.0);
  const double t0 = world.time();
  const std::uint64_t s_tilt = world.stepCount();
  long long iterations = 0;
  double next_report = t0;
  bool onset = false, passed = false;
  // With a slip window: the slides of the last `window` steps, the oldest
  // at `head` (0 before the tilt's start). Without (0): one slot, always 0,
  // so the slip is the total slide passing the threshold.
  const bool windowed = spec.slip_window_s > 0.0;
  const auto window =
      windowed ? static_cast<std::size_t>(std::max(1.0, std::round(spec.slip_window_s / spec.h))) : std::size_t{1};
  std::vector<double> recent(window, 0.0);
  std::size_t head = 0;
  while (true) {
    world.step();
    iterations += world.stats().solve.iterations;
    const double angle = tiltAngleDeg(world.body(rig.lower));
    const double slide = slideOf() - slide0;
    const double before = recent[head];  // the slide one window ago (0 without a window)
    if (windowed) {
      recent[head] = slide;
      head = (head + 1) % window;
    }
    res.max_lift_m = std::max(res.max_lift_m, liftOf());
    if (!onset && slide >= spec.onset_threshold_m) {
      onset = true;
      res.onset_deg = angle;
    }
    if (!passed && slide >= spec.slide_threshold_m) {
      passed = true;
      res.slide_deg = angle;
    }
    if (slide - before >= spec.slide_threshold_m) {
      res.slid = true;
      res.tilt_deg = angle;
      res.creep_m = windowed ? before : 0.0;
      break;
    }
    if (angle >= spec.max_tilt_deg) {
      res.tilt_deg = angle;
      break;
    }
    if (spec.progress && world.time() >= next_report) {
      spec.progress("tilt", angle, slide, world.stats());
      next_report += spec.progress_interval_s;
    }
  }
  res.tilt_s = world.time() - t0;
  const std::uint64_t tilt_steps = world.stepCount() - s_tilt;
  res.mean_iterations = tilt_steps ? static_cast<double>(iterations) / static_cast<double>(tilt_steps) : 0.0;
}

}  // namespace

TiltBoxResult runTiltBox(const TiltBoxSpec& spec) {
  const auto wall0 = std::chrono::steady_clock::now();
  validateSpec(spec);
  TiltBoxResult res;
  const RigSize rs(spec);
  const World::Settings settings = rigSettings(spec);
  World world(settings);
  const RigMaterials mats = setupRigMaterials(spec, world.materials());
  const std::vector<double> diam = sampleRigDiameters(spec, rs, res);
  const double thr = defaultKeThreshold(diam, spec.psd.density, settings.gravity.z());

  const std::uint64_t fill_steps = fillRig(world, settings, spec, rs, mats, diam, thr, res);
  const Rig rig = buildRig(world, spec, rs, mats, res);
  turnToStart(world, rig, spec.start_deg);
  recordPacking(world.particles(), spec, rs, res);
  restRig(world, rig, spec, thr, res);
  tiltRig(world, rig, spec, res);

  res.steps = fill_steps + world.stepCount();
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return res;
}

}  // namespace berm_sim
