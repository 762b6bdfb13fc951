#include "berm_sim/core/world.h"

#include <Eigen/Dense>
#include <algorithm>
#include <iterator>
#include <chrono>
#include <cmath>
#include <cstring>
#include <set>

#include <omp.h>

#include "berm_sim/core/spook.h"
#include "berm_sim/core/trimesh.h"

namespace berm_sim {
namespace {

using Clock = std::chrono::steady_clock;
double seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}


PlaneGeom worldPlane(const Shape& s, const Pose& pose) {
  PlaneGeom p;
  p.normal = (pose.rot * s.plane.normal).normalized();
  p.offset = s.plane.offset + p.normal.dot(pose.pos);
  return p;
}

inline bool shapesInteract(const Shape& a, const Shape& b) {
  return (a.group & b.mask) && (b.group & a.mask);
}

/// Loops over [0, n) that are worth threads only for many items: below this,
/// the parallel region costs more than it saves.
constexpr std::int64_t kParallelMin = 4096;

/// Looks up `key` in a key-sorted list, advancing `cursor` (keys are queried
/// in ascending order).
template <class List>
const typename List::value_type* findStored(const List& list, std::size_t& cursor, std::uint64_t key) {
  while (cursor < list.size() && list[cursor].key < key) ++cursor;
  if (cursor < list.size() && list[cursor].key == key) return &list[cursor];
  return nullptr;
}

/// Whether an approaching contact (normal velocity un < 0, penetration
/// depth) is an impact this step: it is when the gap closes within the
/// step, or when the SPOOK normal row would already act on it, which for
/// gap g happens once g < tau |un| (from -a g + Upsilon un > un). Without the
/// second condition the compliant row would brake the approach over a few
/// steps, inelastically, before Newton's law is applied.
bool reachesContact(double un, double depth, double upsilon, double h) {
  const double d = 0.25 * (1.0 / upsilon - 1.0);  // tau / h
  return -depth < (d + 1.0) * h * -un;
}

}  // namespace

World::World() : World(Settings{}) {}

World::World(const Settings& s) : settings_(s), threads_(s.threads > 1 ? s.threads : 1) {
  Body ground;
  ground.name = "world";
  ground.motion = MotionType::Static;
  ground.mass = 0.0;
  bodies_.push_back(ground);
}

std::uint32_t World::addBody(const Body& b) {
  if (b.dynamic()) {
    if (!(b.mass > 0.0) || !std::isfinite(b.mass)) {
      throw std::invalid_argument("body '" + b.name + "': mass must be positive and finite");
    }
    const std::string why = checkInertia(b.inertia);
    if (!why.empty()) throw std::invalid_argument("body '" + b.name + "': " + why);
  }
  bodies_.push_back(b);
  bodies_.back().shapes.clear();
  return static_cast<std::uint32_t>(bodies_.size() - 1);
}

std::uint32_t World::addShape(std::uint32_t body, const Shape& s) {
  if (body >= bodies_.size()) throw std::out_of_range("addShape: no body " + std::to_string(body));
  if (s.type == ShapeType::Mesh && !s.mesh) throw std::invalid_argument("addShape: mesh shape without mesh");
  shapes_.push_back(s);
  shapes_.back().body = body;
  bodies_[body].shapes.push_back(static_cast<std::uint32_t>(shapes_.size() - 1));
  return static_cast<std::uint32_t>(shapes_.size() - 1);
}

std::uint32_t World::addJoint(const Joint& j) {
  if (j.body_a >= bodies_.size() || j.body_b >= bodies_.size() || j.body_a == j.body_b) {
    throw std::invalid_argument("joint '" + j.name + "': invalid bodies");
  }
  if (j.type == JointType::VelocityCoupling) {
    const std::size_t n = j.terms.size();
    if (n < 2 || n > static_cast<std::size_t>(kMaxCouplingTerms)) {
      throw std::invalid_argument("joint '" + j.name + "': a velocity coupling needs 2 to " +
                                  std::to_string(kMaxCouplingTerms) + " terms, got " + std::to_string(n));
    }
    if (j.terms[0].body != j.body_a || j.terms[1].body != j.body_b) {
      throw std::invalid_argument("joint '" + j.name + "': body_a and body_b must be the first two terms' bodies");
    }
    for (std::size_t i = 0; i < n; ++i) {
      const CouplingTerm& t = j.terms[i];
      if (t.body >= bodies_.size() || !(t.axis.norm() > 0.0) || !std::isfinite(t.coefficient)) {
        throw std::invalid_argument("joint '" + j.name + "': coupling term " + std::to_string(i) +
                                    " has an invalid body, axis or coefficient");
      }
      for (std::size_t k = 0; k < i; ++k) {
        if (j.terms[k].body == t.body) {
          throw std::invalid_argument("joint '" + j.name + "': coupling terms " + std::to_string(k) + " and " +
                                      std::to_string(i) + " act on the same body (merge them)");
        }
      }
    }
  }
  joints_.push_back(j);
  return static_cast<std::uint32_t>(joints_.size() - 1);
}

Solver& World::solver() {
  if (settings_.solver == "hybrid") return hybrid_;
  if (settings_.solver == "pgs") return pgs_;
  throw std::invalid_argument("unknown solver '" + settings_.solver + "' (use hybrid or pgs)");
}

// ------------------------------------------------------------------ step ----

void World::step() {
  const auto t0 = Clock::now();
  stats_ = StepStats{};
  stats_.step = step_count_;
  governor_.configure(settings_.threads, settings_.adaptive_threads);
  threads_ = governor_.threads();
  stats_.threads = threads_;
  StageTimes& st = stats_.stages;
  auto lap = [last = t0](double& stage) mutable {
    const auto now = Clock::now();
    stage += seconds(last, now);
    last = now;
  };
  ke_before_step_ = kineticEnergy();
  prepareBodies();
  lap(st.prepare);
  collide();
  lap(st.collide);
  const auto t1 = Clock::now();
  buildRows();
  lap(st.rows);
  impactStage();
  lap(st.impact);
  spookRhs();
  applyForces();
  lap(st.forces);
  warmStart();
  lap(st.warm_start);
  colorSphereContacts();
  packSphereBatches();
  lap(st.colouring);
  applyWarmStart();
  lap(st.warm_start);
  solveMain();
  lap(st.sweeps);
  st.direct = stats_.solve.wall_direct_s;
  st.sweeps -= st.direct;
  const auto t2 = Clock::now();
  integrate();
  storeImpulses();
  time_ += settings_.h;
  last_h_ = settings_.h;
  ++step_count_;
  checkState();
  lap(st.integrate);
  stats_.wall_collide_s = seconds(t0, t1);
  stats_.wall_solve_s = seconds(t1, t2);
  stats_.wall_total_s = seconds(t0, Clock::now());
  // Work at a fixed thread count: particle passes plus contact-row updates.
  const double contacts = double(stats_.solve.sphere_contacts) + stats_.solve.body_contacts + stats_.solve.joint_rows;
  const double impact = double(stats_.impact.sphere_contacts) + stats_.impact.body_contacts + stats_.impact.joint_rows;
  governor_.record(stats_.wall_total_s, double(particles_.size()) + contacts * (stats_.solve.iterations + 1) +
                                            impact * stats_.impact.iterations);
}

void World::updateSleep() {
  const std::size_t np = particles_.size();
  if (!(settings_.sleep_speed > 0.0)) {
    asleep_.clear();
    still_steps_.clear();
    return;
  }
  asleep_.resize(np, 0);
  still_steps_.resize(np, 0);
  const double vs = settings_.sleep_speed, vs2 = vs * vs;
  const int need = std::max(1, settings_.sleep_steps);
  std::uint32_t sleeping = 0;
  for (std::size_t i = 0; i < np; ++i) {
    if (!(particles_.inv_mass[i] > 0.0)) {
      asleep_[i] = 0;
      continue;
    }
    const Vec3& x = particles_.x[i];
    bool in_region = false;
    for (const Aabb& r : wake_regions_)
      if ((x.array() >= r.lo.array()).all() && (x.array() <= r.hi.array()).all()) {
        in_region = true;
        break;
      }
    if (in_region) {
      asleep_[i] = 0;
      still_steps_[i] = 0;
      continue;
    }
    if (!asleep_[i]) {
      const double r = particles_.radius[i];
      const bool still = particles_.v[i].squaredNorm() < vs2 && particles_.w[i].squaredNorm() * r * r < vs2;
      still_steps_[i] = still ? static_cast<std::uint16_t>(std::min<int>(still_steps_[i] + 1, 65535)) : 0;
      if (still_steps_[i] >= need) {
        asleep_[i] = 1;
        particles_.v[i].setZero();
        particles_.w[i].setZero();
      }
    }
    sleeping += asleep_[i];
  }
  stats_.sleeping = sleeping;
}

void World::prepareBodies() {
  const std::size_t np = particles_.size(), nb = bodies_.size();
  updateSleep();
  sb_.num_particles = static_cast<std::uint32_t>(np);
  sb_.m.resize(np + nb);
  sb_.inv_inertia_body.resize(nb);
  sb_.movable.resize(np + nb);
  const bool any_asleep = stats_.sleeping > 0;
  const std::int64_t n = static_cast<std::int64_t>(np);
#pragma omp parallel for schedule(static) num_threads(threads_) if (n > kParallelMin)
  for (std::int64_t i = 0; i < n; ++i) {
    sb_.m[i].v = particles_.v[i];
    sb_.m[i].w = particles_.w[i];
    // A sleeping particle is fixed for this step.
    const bool frozen = any_asleep && asleep_[i];
    sb_.m[i].inv_mass = frozen ? 0.0 : particles_.inv_mass[i];
    sb_.m[i].inv_inertia = frozen ? 0.0 : particles_.inv_inertia[i];
    sb_.movable[i] = !frozen && particles_.inv_mass[i] > 0.0;
  }
  for (std::size_t b = 0; b < nb; ++b) {
    const Body& body = bodies_[b];
    sb_.m[np + b].v = body.v;
    sb_.m[np + b].w = body.w;
    sb_.m[np + b].inv_mass = body.invMass();
    sb_.m[np + b].inv_inertia = 0.0;
    sb_.inv_inertia_body[b] = body.invInertiaWorld();
    sb_.movable[np + b] = body.dynamic();
  }
}

// --------------------------------------------------------------- collide ----

void World::collide() {
  // sphere_contacts_ is sized by collideParticlePairs: it keeps the records
  // of the last step (each is overwritten whole) instead of constructing them.
  body_contacts_.clear();
  collideParticlePairs();
  num_pp_contacts_ = static_cast<std::uint32_t>(sphere_contacts_.size());
  collideParticleShapes();
  collideBodyShapes();
}

bool World::pairListStale(double grid_margin) const {
  const std::size_t np = particles_.size();
  if (pairs_x_.size() != np || grid_margin != pairs_margin_ || settings_.pair_skin != pairs_setting_ ||
      settings_.grid_cell != pairs_cell_)
    return true;
  const double limit2 = 0.25 * pairs_skin_ * pairs_skin_;
  for (std::size_t i = 0; i < np; ++i) {
    if (particles_.radius[i] != pairs_r_[i]) return true;
    if ((particles_.x[i] - pairs_x_[i]).squaredNorm() > limit2) return true;
  }
  return false;
}

void World::collideParticlePairs() {
  const std::size_t np = particles_.size();
  if (np < 2) {
    // The grid is still built: shape queries use it.
    grid_.build(particles_.x, particles_.radius, 0.0, settings_.grid_cell, threads_);
    sphere_contacts_.clear();
    pairs_.clear();
    pairs_x_.clear();
    stats_.pairs_rebuilt = true;
    return;
  }
  double rmax = 0.0;
  for (double r : particles_.radius) rmax = std::max(rmax, r);
  const double grid_margin = margin(rmax);
  // Verlet list: a pair closer than r_i + r_j + margin now was closer than
  // r_i + r_j + margin + skin when the list was built, as long as neither
  // particle moved more than skin / 2 since; the grid's boxes, inflated by
  // the same half skin, still cover every particle for the shape queries.
  if (pairListStale(grid_margin)) {
    double skin = settings_.pair_skin;
    if (skin < 0.0) {
      // Automatic: a tenth of the mean radius, or what the fastest particle
      // covers in 8 steps (rock thrown off by the truck), at most the mean
      // radius.
      double rsum = 0.0, v2max = 0.0;
      for (std::size_t i = 0; i < np; ++i) {
        rsum += particles_.radius[i];
        v2max = std::max(v2max, particles_.v[i].squaredNorm());
      }
      const double r_mean = rsum / np;
      skin = std::min(r_mean, std::max(0.1 * r_mean, 8.0 * settings_.h * std::sqrt(v2max)));
    }
    grid_.build(particles_.x, particles_.radius, grid_margin + skin, settings_.grid_cell, threads_);
    grid_.findPairs(particles_.x, particles_.radius, grid_margin + skin, pairs_, threads_);
    pairs_x_ = particles_.x;
    pairs_r_ = particles_.radius;
    pairs_margin_ = grid_margin;
    pairs_skin_ = skin;
    pairs_setting_ = settings_.pair_skin;
    pairs_cell_ = settings_.grid_cell;
    stats_.pairs_rebuilt = true;
  }
  stats_.candidate_pairs = static_cast<std::uint32_t>(pairs_.size());
  // Each candidate is tested in parallel, the hits are listed in pair order
  // and their contacts made in parallel into place: the list is the same for
  // any thread count.
  const std::int64_t npairs = static_cast<std::int64_t>(pairs_.size());
  pair_cp_.resize(npairs);
  pair_valid_.resize(npairs);
#pragma omp parallel for schedule(static) num_threads(threads_) if (npairs > 4096)
  for (std::int64_t k = 0; k < npairs; ++k) {
    const auto [i, j] = pairs_[k];
    const double ri = particles_.radius[i], rj = particles_.radius[j];
    pair_valid_[k] = (sb_.movable[i] || sb_.movable[j]) &&
                     collideSphereSphere(particles_.x[i], ri, particles_.x[j], rj,
                                         margin(std::min(ri, rj)), &pair_cp_[k]);
  }
  pair_hits_.clear();
  for (std::int64_t k = 0; k < npairs; ++k) {
    if (pair_valid_[k]) pair_hits_.push_back(static_cast<std::uint32_t>(k));
  }
  const std::int64_t nhits = static_cast<std::int64_t>(pair_hits_.size());
  sphere_contacts_.resize(nhits);
#pragma omp parallel for schedule(static) num_threads(threads_) if (nhits > 2048)
  for (std::int64_t m = 0; m < nhits; ++m) {
    const std::uint32_t k = pair_hits_[m];
    const auto [i, j] = pairs_[k];
    makeSphereContact(i, j, true, 0, 0, pair_cp_[k], particles_.material[j], particles_.radius[j],
                      sphere_contacts_[m]);
  }
}

void World::collideParticleShapes() {
  const std::size_t np = particles_.size();
  if (np == 0) return;
  double rmax = 0.0;
  for (double r : particles_.radius) rmax = std::max(rmax, r);
  ContactPoint cps[8];
  for (std::uint32_t s = 0; s < shapes_.size(); ++s) {
    const Shape& shape = shapes_[s];
    if (!(shape.mask & 1u)) continue;  // particles are in group 1
    const Body& body = bodies_[shape.body];
    const Pose pose = body.pose * shape.local;
    const std::uint32_t eb = entityOfBody(shape.body);
    const bool b_dynamic = body.dynamic();

    auto emit = [&](std::uint32_t i, int n, double rolling_radius, double eff_d) {
      for (int k = 0; k < n; ++k) {
        if (b_dynamic) {
          const std::uint64_t key = (std::uint64_t(s) << 40) | (std::uint64_t(i) << 8) | std::uint64_t(k);
          addBodyContact(i, eb, key, cps[k], materials_.pair(particles_.material[i], shape.material),
                         rolling_radius, eff_d, true);
        } else {
          sphere_contacts_.emplace_back();
          makeSphereContact(i, eb, false, s, k, cps[k], shape.material, 0.0, sphere_contacts_.back());
        }
      }
    };

    if (shape.type == ShapeType::Plane) {
      // Every particle against the plane, tested in parallel; the contacts
      // are then made in particle order.
      const PlaneGeom plane = worldPlane(shape, pose);
      plane_hit_.resize(np);
      plane_cp_.resize(np);
      const std::int64_t n_i = static_cast<std::int64_t>(np);
#pragma omp parallel for schedule(static) num_threads(threads_) if (n_i > kParallelMin)
      for (std::int64_t i = 0; i < n_i; ++i) {
        const double r = particles_.radius[i];
        plane_hit_[i] = (sb_.movable[i] || b_dynamic) &&
                        collideSpherePlane(particles_.x[i], r, plane, margin(r), &plane_cp_[i]) > 0;
      }
      for (std::uint32_t i = 0; i < np; ++i) {
        if (!plane_hit_[i]) continue;
        cps[0] = plane_cp_[i];
        const double r = particles_.radius[i];
        emit(i, 1, r, 2.0 * r);
      }
      continue;
    }
    Aabb box = shapeBounds(shape, pose);
    box.lo.array() -= rmax + margin(rmax);
    box.hi.array() += rmax + margin(rmax);
    grid_.query(box, query_);
    for (std::uint32_t i : query_) {
      if (!sb_.movable[i] && !b_dynamic) continue;
      const Vec3& c = particles_.x[i];
      const double r = particles_.radius[i];
      const double m = margin(r);
      int n = 0;
      double eff_d = 2.0 * r;
      switch (shape.type) {
        case ShapeType::Sphere:
          n = collideSphereSphere(c, r, pose.pos, shape.radius, margin(std::min(r, shape.radius)), cps);
          eff_d = 1.0 / (0.5 / r + 0.5 / shape.radius);
          break;
        case ShapeType::Box: n = collideSphereBox(c, r, pose, shape.half_extents, m, cps); break;
        case ShapeType::Cylinder:
          n = collideSphereCylinder(c, r, pose, shape.radius, shape.half_height, m, cps);
          break;
        case ShapeType::Mesh: n = shape.mesh->collideSphere(c, r, pose, m, cps, 8); break;
        case ShapeType::Plane: break;
      }
      emit(i, n, r, eff_d);
    }
  }
}

void World::collideBodyShapes() {
  // Bodies joined by a joint do not collide with each other (by default).
  std::set<std::pair<std::uint32_t, std::uint32_t>> joined;
  if (settings_.joints_disable_collision) {
    for (const Joint& j : joints_) {
      joined.emplace(std::min(j.body_a, j.body_b), std::max(j.body_a, j.body_b));
    }
  }
  std::vector<Aabb> bounds(shapes_.size());
  std::vector<Pose> poses(shapes_.size());
  for (std::size_t s = 0; s < shapes_.size(); ++s) {
    poses[s] = bodies_[shapes_[s].body].pose * shapes_[s].local;
    bounds[s] = shapeBounds(shapes_[s], poses[s]);
  }
  // Broad phase over the shapes: an AABB tree (planes have unbounded boxes
  // and pair with everything). Pairs come sorted, so contacts keep an order.
  shape_tree_.build(bounds);
  shape_tree_.selfPairs(shape_pairs_);
  ContactPoint cps[8];
  for (const auto& [s1, s2] : shape_pairs_) {
    const Shape *A = &shapes_[s1], *B = &shapes_[s2];
    if (A->body == B->body || !shapesInteract(*A, *B)) continue;
    if (!bodies_[A->body].dynamic() && !bodies_[B->body].dynamic()) continue;
    if (joined.count({std::min(A->body, B->body), std::max(A->body, B->body)})) continue;
    std::uint32_t ia = s1, ib = s2;
    // Order the pair so that A is the "smaller" primitive (sphere < box <
    // cylinder < plane/mesh) as the narrow-phase functions expect.
    auto rank = [](ShapeType t) {
      switch (t) {
        case ShapeType::Sphere: return 0;
        case ShapeType::Box: return 1;
        case ShapeType::Cylinder: return 2;
        case ShapeType::Mesh: return 3;
        case ShapeType::Plane: return 4;
      }
      return 5;
    };
    if (rank(A->type) > rank(B->type)) {
      std::swap(A, B);
      std::swap(ia, ib);
    }
    const Pose& pa = poses[ia];
    const Pose& pb = poses[ib];
    const double m = settings_.contact_margin + settings_.margin_per_radius *
                                                    std::max(0.05, A->type == ShapeType::Sphere ? A->radius : 0.05);
    int n = 0;
    double rolling_radius = 0.0, eff_d = 1.0;
    if (B->type == ShapeType::Plane) {
      const PlaneGeom plane = worldPlane(*B, pb);
      switch (A->type) {
        case ShapeType::Sphere:
          n = collideSpherePlane(pa.pos, A->radius, plane, m, cps);
          rolling_radius = A->radius;
          eff_d = 2.0 * A->radius;
          break;
        case ShapeType::Box:
          n = collideBoxPlane(pa, A->half_extents, plane, m, cps);
          eff_d = 2.0 * A->half_extents.minCoeff();
          break;
        case ShapeType::Cylinder:
          n = collideCylinderPlane(pa, A->radius, A->half_height, plane, m, cps);
          rolling_radius = A->radius;
          eff_d = 2.0 * A->radius;
          break;
        default: break;
      }
    } else if (A->type == ShapeType::Sphere) {
      rolling_radius = A->radius;
      eff_d = 2.0 * A->radius;
      switch (B->type) {
        case ShapeType::Sphere:
          n = collideSphereSphere(pa.pos, A->radius, pb.pos, B->radius, m, cps);
          eff_d = 1.0 / (0.5 / A->radius + 0.5 / B->radius);
          break;
        case ShapeType::Box: n = collideSphereBox(pa.pos, A->radius, pb, B->half_extents, m, cps); break;
        case ShapeType::Cylinder:
          n = collideSphereCylinder(pa.pos, A->radius, pb, B->radius, B->half_height, m, cps);
          break;
        case ShapeType::Mesh: n = B->mesh->collideSphere(pa.pos, A->radius, pb, m, cps, 8); break;
        default: break;
      }
    }
    // Other pairs (box-box, cylinder-box, mesh-mesh, ...) are not generated.
    const ContactMaterial& mat = materials_.pair(A->material, B->material);
    for (int k = 0; k < n; ++k) {
      const std::uint64_t key =
          (1ull << 63) | (std::uint64_t(ia) << 32) | (std::uint64_t(ib) << 8) | std::uint64_t(k);
      addBodyContact(entityOfBody(A->body), entityOfBody(B->body), key, cps[k], mat, rolling_radius, eff_d,
                     A->type == ShapeType::Sphere);
    }
  }
  // Keys of body-body contacts are not generated in ascending order when
  // shapes are swapped; sort that tail so warm starting can merge.
  auto first_bb = std::find_if(body_contacts_.begin(), body_contacts_.end(),
                               [](const BodyContact& c) { return (c.key >> 63) != 0; });
  std::sort(first_bb, body_contacts_.end(), [](const BodyContact& x, const BodyContact& y) { return x.key < y.key; });
}

void World::makeSphereContact(std::uint32_t a, std::uint32_t b_entity, bool b_particle,
                              std::uint32_t b_shape, int sub, const ContactPoint& cp,
                              std::uint16_t mat_b, double rb_radius, SphereContact& c) const {
  c = SphereContact{};
  c.a = a;
  c.b = b_entity;
  c.b_particle = b_particle;
  setSphereContactFrame(c, cp.normal);
  const double depth_half = 0.5 * std::max(cp.depth, 0.0);
  const double r_a = particles_.radius[a];
  c.ra = roundCoefficient(r_a - depth_half);  // float-representable (SphereBatch)
  const double ima = sb_.m[a].inv_mass, iia = sb_.m[a].inv_inertia;
  double imb = 0.0, iib = 0.0, eff_d, r_eff;
  if (b_particle) {
    c.rb = roundCoefficient(rb_radius - depth_half);
    imb = sb_.m[b_entity].inv_mass;
    iib = sb_.m[b_entity].inv_inertia;
    eff_d = 1.0 / (0.5 / r_a + 0.5 / rb_radius);
    r_eff = r_a * rb_radius / (r_a + rb_radius);
    c.key = (std::uint64_t(a) << 32) | (std::uint64_t(b_entity) << 8);
  } else {
    const Body& body = bodies_[b_entity - particles_.size()];
    c.rb = 0.0;
    c.ub = body.pointVelocity(cp.point);
    c.wb = body.w;
    eff_d = 2.0 * r_a;
    r_eff = r_a;
    c.key = (std::uint64_t(b_shape) << 40) | (std::uint64_t(a) << 8) | std::uint64_t(sub);
  }
  const ContactMaterial& m = materials_.pair(particles_.material[a], mat_b);
  const double h = settings_.h;
  const double tau = m.damping_time_s > 0.0 ? m.damping_time_s : settings_.contact_damping_steps * h;
  const SpookCoefficients k =
      SpookCoefficients::make(1.0 / hertzSecantStiffness(m, eff_d, std::max(cp.depth, 0.0)), tau, h);
  c.sigma_n = roundCoefficient(k.sigma);
  c.upsilon = k.upsilon;
  c.rhs_n = k.a * cp.depth;  // -a g with the gap g = -depth (rounded in spookRhs)
  setSphereContactDiagonals(c, ima, iia, imb, iib, settings_.friction_regularization);
  c.mu = roundCoefficient(m.friction);
  c.rolling_bound = iia + iib > 0.0 ? roundCoefficient(m.rolling * r_eff) : 0.0;
  c.spin_bound = iia + iib > 0.0 ? roundCoefficient(hertzSpinFrictionArm(m, eff_d, cp.depth)) : 0.0;
  c.restitution = m.restitution;
  c.depth = cp.depth;
}

void World::addBodyContact(std::uint32_t ea, std::uint32_t eb, std::uint64_t key,
                           const ContactPoint& cp, const ContactMaterial& m, double rolling_radius,
                           double eff_d, bool sphere) {
  BodyContact c;
  c.a = ea;
  c.b = eb;
  c.key = key;
  c.n = cp.normal;
  orthonormalBasis(c.n, c.t1, c.t2);
  const std::size_t np = particles_.size();
  auto centre = [&](std::uint32_t e) { return e < np ? particles_.x[e] : bodies_[e - np].pose.pos; };
  c.ra = cp.point - centre(ea);
  c.rb = cp.point - centre(eb);
  const Vec3 dirs[3] = {c.n, c.t1, c.t2};
  const bool ma = sb_.movable[ea], mb = sb_.movable[eb];
  c.inv_mass_a = ma ? sb_.m[ea].inv_mass : 0.0;
  c.inv_mass_b = mb ? sb_.m[eb].inv_mass : 0.0;
  double diag[kContactRows];
  for (int k = 0; k < kContactRows; ++k) {
    const Vec3 dir = k < 3 ? dirs[k] : dirs[(k - 2) % 3];  // rolling t1, t2; spin n
    c.ang_a[k] = k < 3 ? Vec3(c.ra.cross(dir)) : dir;
    c.ang_b[k] = k < 3 ? Vec3(c.rb.cross(dir)) : dir;
    c.resp_a[k] = ma ? sb_.invInertiaTimes(ea, c.ang_a[k]) : Vec3::Zero();
    c.resp_b[k] = mb ? sb_.invInertiaTimes(eb, c.ang_b[k]) : Vec3::Zero();
    diag[k] = c.ang_a[k].dot(c.resp_a[k]) + c.ang_b[k].dot(c.resp_b[k]);
    if (k < 3) diag[k] += c.inv_mass_a + c.inv_mass_b;
  }
  const double h = settings_.h;
  const double tau = m.damping_time_s > 0.0 ? m.damping_time_s : settings_.contact_damping_steps * h;
  const SpookCoefficients sk =
      SpookCoefficients::make(1.0 / hertzSecantStiffness(m, eff_d, std::max(cp.depth, 0.0)), tau, h);
  c.sigma[0] = sk.sigma;
  c.upsilon = sk.upsilon;
  c.rhs_n = sk.a * cp.depth;
  for (int k = 1; k < kContactRows; ++k) c.sigma[k] = settings_.friction_regularization * diag[k];
  for (int k = 0; k < kContactRows; ++k) c.inv_d[k] = diag[k] + c.sigma[k] > 0.0 ? 1.0 / (diag[k] + c.sigma[k]) : 0.0;
  c.mu = m.friction;
  c.rolling_bound = m.rolling * rolling_radius;
  // Spin friction of the Hertz patch, for a sphere's point contact.
  c.spin_bound = sphere ? hertzSpinFrictionArm(m, eff_d, cp.depth) : 0.0;
  c.restitution = m.restitution;
  c.depth = cp.depth;
  body_contacts_.push_back(c);
}

// ------------------------------------------------------------ build rows ----

void World::buildRows() {
  const double h = settings_.h;
  const double ideal_tau = settings_.joint_damping_steps * h;
  joint_rows_.clear();
  std::vector<JointRow> bounded;
  for (std::uint32_t ji = 0; ji < joints_.size(); ++ji) {
    Joint& j = joints_[ji];
    if (!j.enabled) continue;
    row_specs_.clear();
    const Body* extra[kMaxCouplingTerms];
    for (std::size_t i = 2; i < j.terms.size() && i < std::size_t(kMaxCouplingTerms); ++i) extra[i - 2] = &bodies_[j.terms[i].body];
    jointRows(j, bodies_[j.body_a], bodies_[j.body_b], ideal_tau, row_specs_, extra);
    const bool warm = settings_.warm_start && j.num_rows_last == static_cast<int>(row_specs_.size());
    j.num_rows_last = static_cast<int>(row_specs_.size());
    for (std::size_t k = 0; k < row_specs_.size(); ++k) {
      const JointRowSpec& spec = row_specs_[k];
      JointRow r;
      r.a = entityOfBody(j.body_a);
      r.b = entityOfBody(j.body_b);
      r.la = spec.la;
      r.aa = spec.aa;
      r.lb = spec.lb;
      r.ab = spec.ab;
      r.ma_l = sb_.m[r.a].inv_mass * spec.la;
      r.ma_a = sb_.invInertiaTimes(r.a, spec.aa);
      r.mb_l = sb_.m[r.b].inv_mass * spec.lb;
      r.mb_a = sb_.invInertiaTimes(r.b, spec.ab);
      double d = r.la.dot(r.ma_l) + r.aa.dot(r.ma_a) + r.lb.dot(r.mb_l) + r.ab.dot(r.mb_a);
      r.n_extra = static_cast<std::uint8_t>(spec.n_extra);
      for (int k = 0; k < spec.n_extra; ++k) {
        r.extra[k] = entityOfBody(spec.extra_body[k]);
        r.extra_ang[k] = spec.extra_ang[k];
        r.extra_m_ang[k] = sb_.invInertiaTimes(r.extra[k], spec.extra_ang[k]);
        d += r.extra_ang[k].dot(r.extra_m_ang[k]);
      }
      if (spec.holonomic) {
        const SpookCoefficients sk = SpookCoefficients::make(spec.compliance, spec.damping_time, h);
        r.sigma = sk.sigma;
        r.rhs = -sk.a * spec.g;
        r.upsilon = sk.upsilon;
      } else {
        r.sigma = spec.compliance / h;
        r.rhs = spec.target;
        r.upsilon = 0.0;
      }
      // A tiny relative regularisation keeps redundant ideal constraints
      // (closed loops) factorisable.
      r.sigma += 1e-10 * d;
      if (!(d + r.sigma > 0.0)) continue;  // joint between immovable bodies
      r.inv_d = 1.0 / (d + r.sigma);
      r.lo = spec.lo * h;
      r.hi = spec.hi * h;
      r.joint = ji;
      r.row_in_joint = static_cast<std::uint8_t>(k);
      r.compliant = spec.holonomic && spec.compliance > 0.0;
      r.lambda = warm && k < j.impulse.size() ? j.impulse[k] : 0.0;
      (spec.equality ? joint_rows_ : bounded).push_back(r);
    }
  }
  problem_.num_equality_rows = static_cast<std::uint32_t>(joint_rows_.size());
  joint_rows_.insert(joint_rows_.end(), bounded.begin(), bounded.end());
}

// ---------------------------------------------------------- impact stage ----

void World::impactStage() {
  // Sequential impact sub-stages: each solves Newton's law G v+ = -e G v-
  // for the contacts approaching faster than the impact velocity, with the
  // joints held at velocity level. A contact that starts approaching because
  // of an earlier sub-stage (the next ball of a Newton's cradle) is an impact
  // of the next sub-stage, so an impulse crosses a chain within one step.
  const double vi = settings_.impact_velocity;
  const double h = settings_.h;
  int stage = 0;
  for (; stage < settings_.impact_substages; ++stage) {
    sphere_scratch_.clear();
    impact_index_.clear();
    // Which contacts are impacts (in parallel), then the impacts in order.
    const std::int64_t nc = static_cast<std::int64_t>(sphere_contacts_.size());
    impact_flag_.resize(nc);
    auto normalVelocity = [&](const SphereContact& c) {
      const Vec3 vb = c.b_particle ? sb_.m[c.b].v : c.ub;
      return c.n.dot(sb_.m[c.a].v - vb);
    };
#pragma omp parallel for schedule(static) num_threads(threads_) if (nc > kParallelMin)
    for (std::int64_t i = 0; i < nc; ++i) {
      const SphereContact& c = sphere_contacts_[i];
      const double un = normalVelocity(c);
      impact_flag_[i] = un < -vi && reachesContact(un, c.depth, c.upsilon, h);
    }
    for (std::uint32_t i = 0; i < sphere_contacts_.size(); ++i) {
      if (!impact_flag_[i]) continue;
      const SphereContact& c = sphere_contacts_[i];
      const double un = normalVelocity(c);
      SphereContact ic = c;
      std::fill(std::begin(ic.lambda), std::end(ic.lambda), 0.0);
      ic.rhs_n = -c.restitution * un;
      ic.dn = c.dn - c.sigma_n;  // Newton's law, no compliance
      ic.inv_dn = 1.0 / ic.dn;
      ic.sigma_n = 0.0;
      impact_index_.push_back(i);
      sphere_scratch_.push_back(ic);
    }
    impact_body_contacts_.clear();
    impact_body_index_.clear();
    bool bodies_hit = false;
    for (std::uint32_t i = 0; i < body_contacts_.size(); ++i) {
      const BodyContact& c = body_contacts_[i];
      const double un = c.n.dot(sb_.m[c.a].v - sb_.m[c.b].v) + c.ang_a[0].dot(sb_.m[c.a].w) - c.ang_b[0].dot(sb_.m[c.b].w);
      if (un < -vi && reachesContact(un, c.depth, c.upsilon, h)) {
        BodyContact ic = c;
        std::fill(std::begin(ic.lambda), std::end(ic.lambda), 0.0);
        ic.rhs_n = -c.restitution * un;
        ic.inv_d[0] = 1.0 / (1.0 / c.inv_d[0] - c.sigma[0]);
        ic.sigma[0] = 0.0;
        impact_body_index_.push_back(i);
        impact_body_contacts_.push_back(ic);
        bodies_hit = true;
      }
    }
    if (sphere_scratch_.empty() && impact_body_contacts_.empty()) break;
    impact_rows_.clear();
    std::uint32_t neq = 0;
    if (bodies_hit) {
      for (std::uint32_t k = 0; k < problem_.num_equality_rows; ++k) {
        // Ideal joints hold at velocity level through the impact. Compliant
        // rows (suspension springs, tyre deflection) either take no impulse
        // (a finite stiffness needs a finite deflection, i.e. time, to build
        // up force) or are held like the ideal ones (Settings).
        if (joint_rows_[k].compliant && !settings_.impact_holds_compliant) continue;
        JointRow r = joint_rows_[k];
        r.rhs = 0.0;
        r.lambda = 0.0;
        if (r.compliant) {
          // Held rigid: drop the row's compliance from its diagonal.
          const double d = 1.0 / r.inv_d - r.sigma;
          r.sigma = 1e-10 * d;
          r.inv_d = 1.0 / (d + r.sigma);
        } else {
          r.sigma = 1e-10 / r.inv_d;
        }
        impact_rows_.push_back(r);
      }
      neq = static_cast<std::uint32_t>(impact_rows_.size());
    }
    SolverProblem p;
    p.bodies = &sb_;
    p.joint_rows = &impact_rows_;
    p.num_equality_rows = neq;
    p.body_contacts = &impact_body_contacts_;
    p.sphere_contacts = &sphere_scratch_;
    SolverSettings s;
    s.max_iterations = settings_.impact_iterations;
    s.tolerance = settings_.tolerance;
    s.threads = 1;
    stats_.impact = impact_hybrid_.solve(p, s);
    stats_.impacts += static_cast<std::uint32_t>(sphere_scratch_.size() + impact_body_contacts_.size());
    for (std::uint32_t k : impact_index_) sphere_contacts_[k].impacting = 1;
    for (std::uint32_t k : impact_body_index_) body_contacts_[k].impacting = 1;
  }
  stats_.impact_substages = stage;
}

// ---------------------------------------------------- forces, rhs, solve ----

void World::spookRhs() {
  // Upsilon G v with v the velocity after the impact stage, before forces.
  const std::int64_t nc = static_cast<std::int64_t>(sphere_contacts_.size());
#pragma omp parallel for schedule(static) num_threads(threads_) if (nc > kParallelMin)
  for (std::int64_t i = 0; i < nc; ++i) {
    SphereContact& c = sphere_contacts_[i];
    const Vec3 vb = c.b_particle ? sb_.m[c.b].v : c.ub;
    c.rhs_n = roundCoefficient(c.rhs_n + c.upsilon * c.n.dot(sb_.m[c.a].v - vb));  // float (SphereBatch)
  }
  for (auto& c : body_contacts_) {
    const double un = c.n.dot(sb_.m[c.a].v - sb_.m[c.b].v) + c.ang_a[0].dot(sb_.m[c.a].w) - c.ang_b[0].dot(sb_.m[c.b].w);
    c.rhs_n += c.upsilon * un;
  }
  for (auto& r : joint_rows_) r.rhs += r.upsilon * r.velocity(sb_);
}

void World::applyForces() {
  const double h = settings_.h;
  const Vec3 dvg = h * settings_.gravity;
  const std::size_t np = particles_.size();
  const std::int64_t n = static_cast<std::int64_t>(np);
#pragma omp parallel for schedule(static) num_threads(threads_) if (n > kParallelMin)
  for (std::int64_t i = 0; i < n; ++i) {
    if (sb_.movable[i]) sb_.m[i].v += dvg;
  }
  for (std::size_t b = 0; b < bodies_.size(); ++b) {
    Body& body = bodies_[b];
    if (!body.dynamic()) continue;
    const std::size_t e = np + b;
    if (!body.shaft) {
      sb_.m[e].v += h * body.force / body.mass;
      if (body.gravity) sb_.m[e].v += dvg;
    }
    Vec3 w = sb_.m[e].w + h * (sb_.inv_inertia_body[b] * body.torque);
    if (!body.shaft) {
      // Gyroscopic torque -w x (I w), integrated implicitly with one Newton
      // step in the body frame (Catto, "Numerical Methods", GDC 2015): stable
      // for the fast-spinning, asymmetric bodies where explicit Euler gains
      // energy.
      const Mat3 r = body.pose.rot.toRotationMatrix();
      const Vec3 wb = r.transpose() * w;
      const Mat3& I = body.inertia;
      const Vec3 f = h * wb.cross(I * wb);
      const Mat3 jac = I + h * (skew(wb) * I - skew(I * wb));
      w = r * (wb - jac.partialPivLu().solve(f));
    }
    sb_.m[e].w = w;
  }
}

void World::warmStart() {
  // Looks the contacts' impulses up in the last step's; they are applied to
  // the velocities once the sphere contacts are coloured (applyWarmStart).
  stats_.warm_started = 0;
  if (!settings_.warm_start) return;
  // Particle pairs then particle-shape contacts, each in ascending key order:
  // each thread merges its share of a range with the stored list from the
  // first key of its share on (the result does not depend on the split).
  auto lookUp = [&](const std::vector<StoredImpulse>& prev, std::uint32_t begin, std::uint32_t end) {
    const std::int64_t n = std::int64_t(end) - begin;
    std::uint32_t found = 0;
#pragma omp parallel num_threads(threads_) if (n > kParallelMin) reduction(+ : found)
    {
      const std::int64_t t = omp_get_thread_num(), nt = omp_get_num_threads();
      const std::int64_t i0 = begin + n * t / nt, i1 = begin + n * (t + 1) / nt;
      if (i0 < i1) {
        const std::uint64_t first = sphere_contacts_[i0].key;
        std::size_t cursor = std::size_t(
            std::lower_bound(prev.begin(), prev.end(), first,
                             [](const StoredImpulse& r, std::uint64_t k) { return r.key < k; }) -
            prev.begin());
        for (std::int64_t i = i0; i < i1; ++i) {
          SphereContact& c = sphere_contacts_[i];
          if (const StoredImpulse* s = findStored(prev, cursor, c.key)) {
            s->restore(c.n, c.t1, c.t2, c.lambda);
            ++found;
          }
        }
      }
    }
    stats_.warm_started += found;
  };
  lookUp(prev_pp_, 0, num_pp_contacts_);
  lookUp(prev_ps_, num_pp_contacts_, static_cast<std::uint32_t>(sphere_contacts_.size()));
  std::size_t cursor = 0;
  for (auto& c : body_contacts_) {
    if (const StoredImpulse* s = findStored(prev_body_, cursor, c.key)) {
      s->restore(c.n, c.t1, c.t2, c.lambda);
      ++stats_.warm_started;
    }
  }
  // Stored impulses are forces times the previous step: when h changes,
  // rescale them so the warm start carries the same forces (otherwise a
  // resting pile drops by the missing support on the first step at the new h).
  if (last_h_ > 0.0 && last_h_ != settings_.h) {
    const double scale = settings_.h / last_h_;
    for (auto& c : sphere_contacts_)
      for (double& l : c.lambda) l *= scale;
    for (auto& c : body_contacts_)
      for (double& l : c.lambda) l *= scale;
    for (auto& r : joint_rows_) r.lambda *= scale;
  }
}

void World::colorSphereContacts() {
  // Greedy colouring in key order: contacts of one colour share no movable
  // particle. Deterministic, so the sweep order is the same for any thread
  // count. Up to kMaxColors colours (a particle that touches many smaller
  // ones, as in the 60-700 mm PSD, needs a colour per contact); contacts
  // beyond them run serially after the colours.
  constexpr int kWords = kMaxColors / 64;
  const std::uint32_t nc = static_cast<std::uint32_t>(sphere_contacts_.size());
  color_masks_.assign(sb_.size() * kWords, 0);
  color_count_.assign(kMaxColors + 1, 0);
  color_slot_.resize(nc);
  body_lane_contacts_.clear();
  serial_contacts_.clear();
  serial_source_.clear();
  for (std::uint32_t i = 0; i < nc; ++i) {
    SphereContact& c = sphere_contacts_[i];
    std::uint64_t* ma = &color_masks_[std::size_t(c.a) * kWords];
    const bool b_mov = c.b_particle && sb_.movable[c.b];
    std::uint64_t* mb = b_mov ? &color_masks_[std::size_t(c.b) * kWords] : nullptr;
    int color = kMaxColors;
    for (int w = 0; w < kWords; ++w) {
      const std::uint64_t used = mb ? ma[w] | mb[w] : ma[w];
      if (~used == 0) continue;
      const int bit = __builtin_ctzll(~used);
      color = 64 * w + bit;
      ma[w] |= 1ull << bit;
      if (mb) mb[w] |= 1ull << bit;
      break;
    }
    c.color = static_cast<std::uint16_t>(color);
    color_slot_[i] = color_count_[color]++;  // place within its colour, in key order
    if (color >= kMaxColors) {
      serial_contacts_.push_back(c);
      serial_source_.push_back(i);
    } else if (!c.b_particle) {
      body_lane_contacts_.push_back(i);
    }
  }
  // The sweep order of the colours: those large enough to be worth a barrier
  // first (swept in parallel), then the small ones (swept by one thread).
  // The threshold is a constant, so the order does not depend on threads.
  constexpr std::uint32_t kMinParallelColor = 256;
  constexpr std::uint32_t W = kSphereBatchLanes;
  color_first_lane_.assign(kMaxColors, 0);
  problem_.batch_begin.assign(1, 0);
  problem_.parallel_colors = 0;
  for (int pass = 0; pass < 2; ++pass) {
    for (int k = 0; k < kMaxColors; ++k) {
      const bool large = color_count_[k] >= kMinParallelColor;
      if (color_count_[k] == 0 || large != (pass == 0)) continue;
      color_first_lane_[k] = problem_.batch_begin.back() * W;
      problem_.batch_begin.push_back(problem_.batch_begin.back() + (color_count_[k] + W - 1) / W);
      if (large) ++problem_.parallel_colors;
    }
  }
}

void World::packSphereBatches() {
  // The sweeps stream through a solver-side copy in colour order: each
  // colour's contacts packed kSphereBatchLanes to a batch (structure of
  // arrays, solver.h), in key order within the colour; the contacts beyond
  // kMaxColors are the plain list serial_contacts_. Impulses are copied back
  // to the key-ordered list after the solve. Every contact has its own lane
  // (colorSphereContacts), so the lanes are filled in parallel; the thread
  // that fills a batch's lane 0 sets its lane count and padding.
  constexpr std::uint32_t W = kSphereBatchLanes;
  const std::uint32_t nbatches = problem_.batch_begin[problem_.numColors()];
  sphere_batches_.resize(nbatches);
  sphere_body_lanes_.clear();
  batch_source_.resize(std::size_t(nbatches) * W);
  const std::int64_t nc = static_cast<std::int64_t>(sphere_contacts_.size());
#pragma omp parallel for schedule(static) num_threads(threads_) if (nc > kParallelMin)
  for (std::int64_t i = 0; i < nc; ++i) {
    const SphereContact& c = sphere_contacts_[i];
    if (c.color >= kMaxColors) continue;
    const std::uint32_t in_color = color_slot_[i];
    const std::uint32_t slot = color_first_lane_[c.color] + in_color;
    const int l = static_cast<int>(slot % W);
    SphereBatch& batch = sphere_batches_[slot / W];
    batch.setLane(l, c);
    batch_source_[slot] = static_cast<std::uint32_t>(i);
    if (l == 0) {
      batch.lanes = static_cast<std::uint8_t>(std::min(W, color_count_[c.color] - in_color));
      batch.body_lanes = SphereBatch::kNoBodyLanes;
      if (batch.lanes < W) batch.pad();  // the last batch of a colour
    }
  }
  // Static and kinematic partners' velocities, in key order (one block per
  // batch that has such a lane, in the order of its first such contact).
  for (std::uint32_t i : body_lane_contacts_) {
    const std::uint32_t slot = color_first_lane_[sphere_contacts_[i].color] + color_slot_[i];
    sphere_batches_[slot / W].setBodyLane(static_cast<int>(slot % W), sphere_contacts_[i], sphere_body_lanes_);
  }
}

void World::applyWarmStart() {
  // The looked-up impulses (warmStart) on the velocities: colour by colour,
  // so each particle takes its contacts' impulses in the same order for any
  // thread count (one contact per movable particle in a colour: the large
  // colours in parallel); then the small colours, the serial contacts, the
  // body contacts and the joint rows.
  if (!settings_.warm_start) return;
  const std::int64_t nparallel = problem_.parallel_colors;
  const std::int64_t nc = static_cast<std::int64_t>(sphere_contacts_.size());
  const std::vector<std::uint32_t>& begin = problem_.batch_begin;
  SphereBatch* batches = sphere_batches_.data();
#pragma omp parallel num_threads(threads_) if (nc > kParallelMin)
  for (std::int64_t k = 0; k < nparallel; ++k) {
#pragma omp for schedule(static)
    for (std::int64_t i = begin[k]; i < std::int64_t(begin[k + 1]); ++i)
      applySphereBatchImpulses(batches + i, batches + i + 1, sb_);
  }
  applySphereBatchImpulses(batches + begin[nparallel], batches + begin[problem_.numColors()], sb_);
  for (const auto& c : serial_contacts_) applySphereContactImpulse(c, sb_);
  for (const auto& c : body_contacts_) applyBodyContactImpulse(c, sb_);
  for (const auto& r : joint_rows_) r.apply(sb_, r.lambda);
}

void World::solveMain() {
  problem_.bodies = &sb_;
  problem_.joint_rows = &joint_rows_;
  problem_.body_contacts = &body_contacts_;
  problem_.sphere_batches = &sphere_batches_;
  problem_.sphere_body_lanes = &sphere_body_lanes_;
  problem_.sphere_friction_regularization = settings_.friction_regularization;
  problem_.sphere_contacts = &serial_contacts_;
  SolverSettings s;
  s.max_iterations = settings_.iterations;
  s.tolerance = settings_.tolerance;
  s.threads = threads_;
  const auto t0 = Clock::now();
  stats_.solve = solver().solve(problem_, s);
  stats_.wall_iterate_s = seconds(t0, Clock::now());
  constexpr std::uint32_t W = kSphereBatchLanes;
  const std::int64_t nb_i = static_cast<std::int64_t>(sphere_batches_.size());
#pragma omp parallel for schedule(static) num_threads(threads_) if (nb_i * W > kParallelMin)
  for (std::int64_t k = 0; k < nb_i; ++k) {
    const SphereBatch& batch = sphere_batches_[k];
    for (int l = 0; l < batch.lanes; ++l) batch.getImpulses(l, sphere_contacts_[batch_source_[k * W + l]]);
  }
  for (std::size_t i = 0; i < serial_contacts_.size(); ++i) {
    std::copy(std::begin(serial_contacts_[i].lambda), std::end(serial_contacts_[i].lambda),
              std::begin(sphere_contacts_[serial_source_[i]].lambda));
  }
}

// ------------------------------------------------------------- integrate ----

void World::integrate() {
  const double h = settings_.h;
  const std::size_t np = particles_.size();
  const std::int64_t n = static_cast<std::int64_t>(np);
#pragma omp parallel for schedule(static) num_threads(threads_) if (n > kParallelMin)
  for (std::int64_t i = 0; i < n; ++i) {
    particles_.v[i] = sb_.m[i].v;
    particles_.w[i] = sb_.m[i].w;
    particles_.x[i] += h * sb_.m[i].v;
  }
  for (std::size_t b = 0; b < bodies_.size(); ++b) {
    Body& body = bodies_[b];
    body.force.setZero();
    body.torque.setZero();
    if (body.motion == MotionType::Static) continue;
    if (body.dynamic()) {
      body.v = body.shaft ? Vec3::Zero() : sb_.m[np + b].v;
      body.w = sb_.m[np + b].w;
    }
    body.pose.pos += h * body.v;
    const Vec3 half = 0.5 * h * body.w;
    Quat dq(0.0, half.x(), half.y(), half.z());
    Quat& q = body.pose.rot;
    q.coeffs() += (dq * q).coeffs();
    q.normalize();
  }
}

void World::storeImpulses() {
  // Contacts that were not solved because both sides are fixed by sleep keep
  // their stored impulses (a key-ordered merge), so a pile that wakes starts
  // warm instead of from zero (Wang, Servin & Berglund 2016).
  const bool any_asleep = stats_.sleeping > 0;
  auto keepFrozen = [&](const std::vector<StoredImpulse>& prev, auto frozen) {
    kept_.clear();
    if (!any_asleep) return;
    for (const StoredImpulse& r : prev)
      if (frozen(r.key)) kept_.push_back(r);
  };
  auto mergeKept = [&](std::vector<StoredImpulse>& list) {
    if (kept_.empty()) return;
    merged_.clear();
    std::merge(list.begin(), list.end(), kept_.begin(), kept_.end(), std::back_inserter(merged_),
               [](const StoredImpulse& a, const StoredImpulse& b) { return a.key < b.key; });
    list.swap(merged_);
  };
  const std::size_t np = particles_.size();
  auto fixedParticle = [&](std::uint64_t i) { return i < np && !sb_.movable[i]; };
  keepFrozen(prev_pp_, [&](std::uint64_t k) { return fixedParticle(k >> 32) && fixedParticle((k >> 8) & 0xFFFFFFu); });
  prev_pp_.resize(num_pp_contacts_);
  const std::int64_t npp = num_pp_contacts_;
  double pen = 0.0;  // the largest penetration, read in the same passes
#pragma omp parallel for schedule(static) num_threads(threads_) if (npp > kParallelMin) reduction(max : pen)
  for (std::int64_t i = 0; i < npp; ++i) {
    const SphereContact& c = sphere_contacts_[i];
    prev_pp_[i].store(c.key, c.n, c.t1, c.t2, c.lambda);
    pen = std::max(pen, c.depth);
  }
  mergeKept(prev_pp_);
  // Particle-shape contacts here are with non-dynamic shapes; keep only those
  // with static ones (a kinematic shape moves: its old normal is stale).
  keepFrozen(prev_ps_, [&](std::uint64_t k) {
    const std::uint64_t shape = k >> 40;
    return fixedParticle((k >> 8) & 0xFFFFFFFFu) && shape < shapes_.size() &&
           bodies_[shapes_[shape].body].motion == MotionType::Static;
  });
  const std::size_t nps = sphere_contacts_.size() - num_pp_contacts_;
  prev_ps_.resize(nps);
  const std::int64_t nps_i = static_cast<std::int64_t>(nps);
#pragma omp parallel for schedule(static) num_threads(threads_) if (nps_i > kParallelMin) reduction(max : pen)
  for (std::int64_t i = 0; i < nps_i; ++i) {
    const SphereContact& c = sphere_contacts_[num_pp_contacts_ + i];
    prev_ps_[i].store(c.key, c.n, c.t1, c.t2, c.lambda);
    pen = std::max(pen, c.depth);
  }
  mergeKept(prev_ps_);
  prev_body_.resize(body_contacts_.size());
  for (std::size_t i = 0; i < body_contacts_.size(); ++i) {
    const BodyContact& c = body_contacts_[i];
    prev_body_[i].store(c.key, c.n, c.t1, c.t2, c.lambda);
  }
  for (auto& j : joints_) j.impulse.fill(0.0);
  for (const auto& r : joint_rows_) {
    if (r.row_in_joint < joints_[r.joint].impulse.size()) joints_[r.joint].impulse[r.row_in_joint] = r.lambda;
  }
  for (const auto& c : body_contacts_) pen = std::max(pen, c.depth);
  stats_.max_penetration = pen;
}

void World::checkState() {
  const double vmax2 = settings_.max_speed * settings_.max_speed;
  double mass = 0.0;  // for the energy floor below
  for (std::size_t i = 0; i < particles_.size(); ++i) {
    mass += particles_.mass(i);
    if (!particles_.x[i].allFinite() || !particles_.v[i].allFinite() || !particles_.w[i].allFinite()) {
      throw NumericalBlowUp(step_count_, "particle " + std::to_string(i) + " has a non-finite state");
    }
    if (particles_.v[i].squaredNorm() > vmax2) {
      throw NumericalBlowUp(step_count_, "particle " + std::to_string(i) + " speed " +
                                             std::to_string(particles_.v[i].norm()) + " m/s exceeds max_speed");
    }
  }
  for (const Body& b : bodies_) {
    if (!b.pose.pos.allFinite() || !b.pose.rot.coeffs().allFinite() || !b.v.allFinite() || !b.w.allFinite()) {
      throw NumericalBlowUp(step_count_, "body '" + b.name + "' has a non-finite state");
    }
    if (b.v.squaredNorm() > vmax2) {
      throw NumericalBlowUp(step_count_, "body '" + b.name + "' speed exceeds max_speed");
    }
  }
  const double ke = kineticEnergy();
  // Runaway: a thousandfold jump of the kinetic energy within one step
  // (impacts and springs release energy, but not at that rate). The floor
  // scales with the scene: 50 times what gravity gives all the mass in one
  // step from rest, 0.5 M (g h)^2, so that a large heap released from rest
  // (a 4 m berm: ~900 t, ~1 kJ after the first step) is not taken for one.
  for (const Body& b : bodies_)
    if (b.dynamic() && !b.shaft) mass += b.mass;
  const double gh = settings_.gravity.norm() * settings_.h;
  const double floor_j = 1.0 + 50.0 * 0.5 * mass * gh * gh;
  if (ke > 1e3 * ke_before_step_ + floor_j) {
    throw NumericalBlowUp(step_count_, "kinetic energy jumped from " + std::to_string(ke_before_step_) +
                                           " J to " + std::to_string(ke) + " J");
  }
  stats_.kinetic_energy = ke;
}

// ---------------------------------------------------------------- queries ----

double World::kineticEnergy() const {
  double ke = 0.0;
  for (std::size_t i = 0; i < particles_.size(); ++i) {
    if (particles_.inv_mass[i] <= 0.0) continue;
    ke += 0.5 * particles_.v[i].squaredNorm() / particles_.inv_mass[i] +
          0.5 * particles_.w[i].squaredNorm() / particles_.inv_inertia[i];
  }
  for (const Body& b : bodies_) {
    if (!b.dynamic()) continue;
    const Mat3 r = b.pose.rot.toRotationMatrix();
    const Vec3 wb = r.transpose() * b.w;
    if (!b.shaft) ke += 0.5 * b.mass * b.v.squaredNorm();
    ke += 0.5 * wb.dot(b.inertia * wb);
  }
  return ke;
}

std::uint64_t World::stateHash() const {
  std::uint64_t h = 1469598103934665603ull;
  auto mix = [&](const void* data, std::size_t n) {
    const unsigned char* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) {
      h ^= p[i];
      h *= 1099511628211ull;
    }
  };
  for (std::size_t i = 0; i < particles_.size(); ++i) {
    mix(particles_.x[i].data(), 3 * sizeof(double));
    mix(particles_.v[i].data(), 3 * sizeof(double));
    mix(particles_.w[i].data(), 3 * sizeof(double));
  }
  for (const Body& b : bodies_) {
    mix(b.pose.pos.data(), 3 * sizeof(double));
    mix(b.pose.rot.coeffs().data(), 4 * sizeof(double));
    mix(b.v.data(), 3 * sizeof(double));
    mix(b.w.data(), 3 * sizeof(double));
  }
  return h;
}

int World::multibodyDof() const {
  // Coordinates: 6 per dynamic body, 1 per shaft (rotation about its axis).
  std::vector<int> col(bodies_.size(), -1);
  int ncoord = 0;
  for (std::size_t b = 0; b < bodies_.size(); ++b) {
    if (!bodies_[b].dynamic()) continue;
    col[b] = ncoord;
    ncoord += bodies_[b].shaft ? 1 : 6;
  }
  std::vector<JointRowSpec> specs;
  std::vector<Eigen::RowVectorXd> rows;
  for (const Joint& j : joints_) {
    if (!j.enabled) continue;
    specs.clear();
    const Body* extra[kMaxCouplingTerms];
    for (std::size_t i = 2; i < j.terms.size() && i < std::size_t(kMaxCouplingTerms); ++i) extra[i - 2] = &bodies_[j.terms[i].body];
    jointRows(j, bodies_[j.body_a], bodies_[j.body_b], settings_.h, specs, extra);
    for (const JointRowSpec& s : specs) {
      if (!s.equality) continue;
      Eigen::RowVectorXd r = Eigen::RowVectorXd::Zero(ncoord);
      auto put = [&](std::uint32_t b, const Vec3& l, const Vec3& a) {
        if (col[b] < 0) return;
        const Body& body = bodies_[b];
        if (body.shaft) {
          r[col[b]] += a.dot(body.pose.rot * body.shaft_axis.normalized());
        } else {
          r.segment<3>(col[b]) += l.transpose();
          r.segment<3>(col[b] + 3) += a.transpose();
        }
      };
      put(j.body_a, s.la, s.aa);
      put(j.body_b, s.lb, s.ab);
      for (int k = 0; k < s.n_extra; ++k) put(s.extra_body[k], Vec3::Zero(), s.extra_ang[k]);
      rows.push_back(r);
    }
  }
  if (rows.empty() || ncoord == 0) return ncoord;
  Eigen::MatrixXd g(rows.size(), ncoord);
  for (std::size_t i = 0; i < rows.size(); ++i) g.row(i) = rows[i];
  Eigen::FullPivLU<Eigen::MatrixXd> lu(g);
  lu.setThreshold(1e-9);
  return ncoord - static_cast<int>(lu.rank());
}

}  // namespace berm_sim
