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

}  // namespace

TiltBoxResult runTiltBox(const TiltBoxSpec& spec) {
  const auto wall0 = std::chrono::steady_clock::now();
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

  TiltBoxResult res;
  const double L = spec.inside, hl = 0.5 * L, ch = spec.compartment_height, t = spec.wall;
  const double zi = ch, top = 2.0 * ch;  // interface and top of the upper compartment

  World::Settings settings;
  settings.h = spec.h;
  settings.iterations = spec.iterations;
  settings.tolerance = spec.tolerance;
  settings.threads = spec.threads;
  settings.solver = "hybrid";
  World world(settings);
  const RigMaterials mats = setupRigMaterials(spec, world.materials());

  const double inside_volume = L * L * top;
  std::vector<double> diam = sampleDiametersForVolume(spec.psd, inside_volume * spec.packing_guess, spec.seed);
  if (diam.empty()) throw std::invalid_argument("tilt box: no particles sampled");
  res.d_min_m = *std::min_element(diam.begin(), diam.end());
  res.d_max_m = *std::max_element(diam.begin(), diam.end());
  if (res.d_max_m >= ch) throw std::invalid_argument("tilt box: the largest particle does not fit a compartment");
  const double thr = defaultKeThreshold(diam, spec.psd.density, settings.gravity.z());

  // --- 1. fill a box of planes ---
  MouldSpec ms;
  const Vec3 n[5] = {Vec3::UnitZ(), Vec3::UnitX(), -Vec3::UnitX(), Vec3::UnitY(), -Vec3::UnitY()};
  const double off[5] = {0.0, -hl, -hl, -hl, -hl};
  for (int i = 0; i < 5; ++i) ms.planes.push_back(PlaneGeom{n[i], off[i]});
  ms.box_lo = Vec3(-hl, -hl, 0.0);
  ms.box_hi = Vec3(hl, hl, top);
  ms.trim_z = top;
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
  ms.ke_threshold_j = thr;
  ms.progress = spec.fill_progress;
  if (spec.progress) spec.progress("fill", 0.0, 0.0, StepStats());
  MouldFillReport fr;
  world.particles() = fillMould(ms, diam, settings, world.materials(), fr);
  res.unplaced = fr.unplaced;
  res.fill_s = fr.fill_s;
  res.steps += fr.steps;

  // --- 2. the rig ---
  // Lower compartment: kinematic, its frame at the centre of the interface.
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
  // Upper frame: four walls, no floor; centre of mass at mid-height.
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
  upper.pose.pos = Vec3(0.0, 0.0, zi + 0.5 * ch);
  const std::uint32_t up_id = world.addBody(upper);
  for (const Wall& w : walls) addBox(world, up_id, w.he, w.c, mats.box);
  // The guide: the frame slides along the rig's x (downhill) and may rise
  // off its seat (the shear zone dilates) but not sink below it; it does not
  // turn. A light carriage (no shapes) carries the two prismatic joints.
  Body carriage;
  carriage.name = "tilt_box_carriage";
  carriage.mass = 1e-3 * upper.mass;
  carriage.inertia = sphereInertia(carriage.mass, 0.1);
  carriage.gravity = false;
  carriage.pose.pos = Vec3(0.0, 0.0, zi);
  const std::uint32_t car_id = world.addBody(carriage);
  Joint slide;
  slide.name = "tilt_box_slide";
  slide.type = JointType::Prismatic;
  slide.body_a = lo_id;
  slide.body_b = car_id;
  const Quat z_to_x(Eigen::AngleAxisd(0.5 * kPi, Vec3::UnitY()));
  slide.frame_a.rot = z_to_x;
  slide.frame_b.rot = z_to_x;
  const std::uint32_t guide_id = world.addJoint(slide);
  Joint lift;
  lift.name = "tilt_box_lift";
  lift.type = JointType::Prismatic;
  lift.body_a = car_id;
  lift.body_b = up_id;
  lift.frame_b.pos = Vec3(0.0, 0.0, -0.5 * ch);
  lift.limit.enabled = true;
  lift.limit.lower = 0.0;
  const std::uint32_t lift_id = world.addJoint(lift);

  // Set to the start angle: rig and particles turn about the pivot.
  if (spec.start_deg > 0.0) {
    const Quat q(Eigen::AngleAxisd(spec.start_deg * kDeg, Vec3::UnitY()));
    const Vec3 pivot = world.body(lo_id).pose.pos;
    world.body(lo_id).pose.rot = q;
    for (std::uint32_t b : {up_id, car_id}) {
      Body& u = world.body(b);
      u.pose.pos = pivot + q * (u.pose.pos - pivot);
      u.pose.rot = q;
    }
    Particles& p = world.particles();
    for (std::size_t i = 0; i < p.size(); ++i) p.x[i] = pivot + q * (p.x[i] - pivot);
  }

  const Particles& p = world.particles();
  res.particles = p.size();
  double solid = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double v = 4.0 / 3.0 * kPi * std::pow(p.radius[i], 3);
    solid += v;
    res.rock_mass_kg += v * spec.psd.density;
  }
  res.packing_fraction = solid / inside_volume;

  // --- 3. rest ---
  if (spec.progress) spec.progress("rest", spec.start_deg, 0.0, world.stats());
  // Progress: the rest phase takes a while at PSD x 0.1 (~90,000 particles).
  double next_rest_report = spec.progress_interval_s;
  res.rest_s = settleWorld(world, thr, spec.rest_min_s, spec.rest_max_s, [&](double settled_s) {
    if (!spec.progress || settled_s + 1e-12 < next_rest_report) return;
    next_rest_report += spec.progress_interval_s;
    spec.progress("rest", spec.start_deg, settled_s, world.stats());
  });
  {
    const Body& lb = world.body(lo_id);
    for (std::size_t i = 0; i < p.size(); ++i)
      if ((lb.pose.rot.conjugate() * (p.x[i] - lb.pose.pos)).z() > 0.0) ++res.particles_upper;
  }
  auto slideOf = [&]() {
    return jointPosition(world.joints()[guide_id], world.body(lo_id).pose, world.body(car_id).pose);
  };
  auto liftOf = [&]() {
    return jointPosition(world.joints()[lift_id], world.body(car_id).pose, world.body(up_id).pose);
  };
  const double slide0 = slideOf();

  // --- 4. tilt ---
  const double omega = spec.tilt_rate_deg_s * kDeg;
  world.body(lo_id).w = Vec3(0.0, omega, 0.0);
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
    const double angle = tiltAngleDeg(world.body(lo_id));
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
  res.steps = fr.steps + world.stepCount();
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return res;
}

}  // namespace berm_sim
