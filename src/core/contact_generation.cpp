// Contact generation, the step's first stage (contact_generation.h).
#include "berm_sim/core/contact_generation.h"
#include "berm_sim/core/memory_use.h"

#include <algorithm>
#include <cmath>

#include "berm_sim/core/contact_rows.h"
#include "berm_sim/core/shape_pair_table.h"

namespace berm_sim {
namespace {

inline bool shapesInteract(const Shape& a, const Shape& b) {
  return (a.group & b.mask) && (b.group & a.mask);
}

double largestRadius(const Particles& p) {
  double rmax = 0.0;
  for (double r : p.radius) rmax = std::max(rmax, r);
  return rmax;
}

}  // namespace

void ContactGeneration::run(const StepContext& ctx, std::vector<SphereContact>& sphere,
                            std::vector<BodyContact>& body, StepStats& stats) {
  // `sphere` is sized by particlePairs: it keeps the records of the last
  // step (each is overwritten whole) instead of constructing them.
  body.clear();
  particlePairs(ctx, sphere, stats);
  num_particle_pairs_ = static_cast<std::uint32_t>(sphere.size());
  particlesOnShapes(ctx, sphere, body);
  shapePairs(ctx, body);
}

// ------------------------------------------------------- particle pairs ----

ContactGeneration::PairListNeed ContactGeneration::pairListNeed(const StepContext& ctx, double grid_margin) {
  const Particles& p = ctx.particles;
  const std::size_t np = p.size();
  movers_.clear();
  if (pairs_x_.size() != np || grid_margin != pairs_margin_ || ctx.settings.pair_skin != pairs_setting_ ||
      ctx.settings.grid_cell != pairs_cell_)
    return PairListNeed::kRebuild;
  const double limit2 = 0.25 * pairs_skin_ * pairs_skin_;
  for (std::size_t i = 0; i < np; ++i) {
    if (p.radius[i] != pairs_r_[i]) return PairListNeed::kRebuild;
    if ((p.x[i] - pairs_x_[i]).squaredNorm() > limit2) movers_.push_back(static_cast<std::uint32_t>(i));
  }
  if (movers_.empty()) return PairListNeed::kNothing;
  if (movers_.size() > np / 4) return PairListNeed::kRebuild;
  if (ctx.settings.pair_skin < 0.0) {
    // The automatic skin follows the fastest particle: a list kept through
    // an impact with the skin of a berm at rest would re-list the ploughed
    // rock every step, one kept after it would test far pairs every step.
    const double want = automaticSkin(ctx);
    if (want > 2.0 * pairs_skin_ || want < 0.25 * pairs_skin_) return PairListNeed::kRebuild;
  }
  return PairListNeed::kMovers;
}

double ContactGeneration::automaticSkin(const StepContext& ctx) const {
  // A tenth of the mean radius, or what the fastest particle covers in 8
  // steps (rock thrown off by the truck), at most the mean radius.
  const Particles& p = ctx.particles;
  const std::size_t np = p.size();
  double rsum = 0.0, v2max = 0.0;
  for (std::size_t i = 0; i < np; ++i) {
    rsum += p.radius[i];
    v2max = std::max(v2max, p.v[i].squaredNorm());
  }
  const double r_mean = rsum / np;
  return std::min(r_mean, std::max(0.1 * r_mean, 8.0 * ctx.settings.h * std::sqrt(v2max)));
}

void ContactGeneration::rebuildPairList(const StepContext& ctx, double grid_margin) {
  const Particles& p = ctx.particles;
  double skin = ctx.settings.pair_skin;
  if (skin < 0.0) skin = automaticSkin(ctx);
  grid_.build(p.x, p.radius, grid_margin + skin, ctx.settings.grid_cell, ctx.threads);
  grid_.findPairs(p.x, p.radius, grid_margin + skin, pairs_, ctx.threads);
  pairs_x_ = p.x;
  pairs_r_ = p.radius;
  pairs_margin_ = grid_margin;
  pairs_skin_ = skin;
  pairs_setting_ = ctx.settings.pair_skin;
  pairs_cell_ = ctx.settings.grid_cell;
}

void ContactGeneration::updateMovers(const StepContext& ctx, double grid_margin) {
  // Why this keeps every pair that can touch before its particles are listed
  // again (the Verlet argument, per particle): each particle has its own
  // reference position, and is a mover once it is more than s/2 (s the skin)
  // from it. A pair of two particles that are not movers was listed, or
  // rejected, when the later of the two got its reference: then within its
  // reach + 1.5 s if that was an update, + s if a rebuild; since then the
  // later one moved at most s/2 and the other at most s (s/2 from its own
  // reference, which it may already have been off by s/2). So a pair that
  // was not listed is still farther apart than its reach. The grid, built on
  // the reference positions with boxes inflated by s/2, still covers every
  // particle for the shape queries.
  const Particles& p = ctx.particles;
  const std::size_t np = p.size();
  const double s = pairs_skin_, m = grid_margin;
  for (const std::uint32_t i : movers_) pairs_x_[i] = p.x[i];
  grid_.build(pairs_x_, p.radius, m + s, ctx.settings.grid_cell, ctx.threads);
  mover_flag_.resize(np, 0);
  for (const std::uint32_t i : movers_) mover_flag_[i] = 1;
  pairs_.erase(std::remove_if(pairs_.begin(), pairs_.end(),
                              [&](const std::pair<std::uint32_t, std::uint32_t>& pr) {
                                return mover_flag_[pr.first] || mover_flag_[pr.second];
                              }),
               pairs_.end());
  mover_pairs_.clear();
  for (const std::uint32_t i : movers_) {
    const double ri = p.radius[i];
    // A partner j is within ri + rj + m + 1.5 s of x_i now, so its
    // reference within ri + rj + m + 2 s, where its grid box (inflated by
    // rj + (m + s) / 2) meets a box of half-width ri + m / 2 + 1.5 s.
    const double e = ri + 0.5 * m + 1.5 * s;
    Aabb box;
    box.lo = p.x[i].array() - e;
    box.hi = p.x[i].array() + e;
    grid_.query(box, query_);
    for (const std::uint32_t j : query_) {
      if (j == i || (mover_flag_[j] && j < i)) continue;  // each mover pair once
      const double reach = ri + p.radius[j] + m + 1.5 * s;
      if ((p.x[i] - p.x[j]).squaredNorm() >= reach * reach) continue;
      mover_pairs_.emplace_back(std::min(i, j), std::max(i, j));
    }
  }
  for (const std::uint32_t i : movers_) mover_flag_[i] = 0;
  std::sort(mover_pairs_.begin(), mover_pairs_.end());
  merged_pairs_.resize(pairs_.size() + mover_pairs_.size());
  std::merge(pairs_.begin(), pairs_.end(), mover_pairs_.begin(), mover_pairs_.end(), merged_pairs_.begin());
  pairs_.swap(merged_pairs_);
}

void ContactGeneration::particlePairs(const StepContext& ctx, std::vector<SphereContact>& sphere,
                                      StepStats& stats) {
  const Particles& p = ctx.particles;
  const std::size_t np = p.size();
  const int threads = ctx.threads;
  if (np < 2) {
    // The grid is still built: shape queries use it.
    grid_.build(p.x, p.radius, 0.0, ctx.settings.grid_cell, threads);
    sphere.clear();
    pairs_.clear();
    pairs_x_.clear();
    stats.pairs_rebuilt = true;
    return;
  }
  const double grid_margin = ctx.margin(largestRadius(p));
  // Verlet list: a pair closer than r_i + r_j + margin now was closer than
  // r_i + r_j + margin + skin when the list was built, as long as neither
  // particle moved more than skin / 2 since; the grid's boxes, inflated by
  // the same half skin, still cover every particle for the shape queries.
  switch (pairListNeed(ctx, grid_margin)) {
    case PairListNeed::kNothing:
      break;
    case PairListNeed::kMovers:
      updateMovers(ctx, grid_margin);
      stats.pairs_rebuilt = true;
      stats.pairs_movers = static_cast<std::uint32_t>(movers_.size());
      break;
    case PairListNeed::kRebuild:
      rebuildPairList(ctx, grid_margin);
      stats.pairs_rebuilt = true;
      break;
  }
  stats.candidate_pairs = static_cast<std::uint32_t>(pairs_.size());
  // Each candidate is tested in parallel, the hits are listed in pair order
  // and their contacts made in parallel into place: the list is the same for
  // any thread count. The hits' contact points are computed again where the
  // contacts are made rather than kept for every candidate (56 bytes a
  // candidate, about 4.5 candidates a particle in a berm: issue #10's memory).
  const std::int64_t npairs = static_cast<std::int64_t>(pairs_.size());
  pair_valid_.resize(npairs);
  const SolverBodies& sb = ctx.sb;
  auto touch = [&](std::uint32_t i, std::uint32_t j, ContactPoint* cp) {
    const double ri = p.radius[i], rj = p.radius[j];
    return collideSphereSphere(p.x[i], ri, p.x[j], rj, ctx.margin(std::min(ri, rj)), cp);
  };
#pragma omp parallel for schedule(static) num_threads(threads) if (npairs > 4096)
  for (std::int64_t k = 0; k < npairs; ++k) {
    const auto [i, j] = pairs_[k];
    ContactPoint cp;
    pair_valid_[k] = (sb.movable[i] || sb.movable[j]) && touch(i, j, &cp);
  }
  pair_hits_.clear();
  for (std::int64_t k = 0; k < npairs; ++k) {
    if (pair_valid_[k]) pair_hits_.push_back(static_cast<std::uint32_t>(k));
  }
  const std::int64_t nhits = static_cast<std::int64_t>(pair_hits_.size());
  sphere.resize(nhits);
#pragma omp parallel for schedule(static) num_threads(threads) if (nhits > 2048)
  for (std::int64_t m = 0; m < nhits; ++m) {
    const std::uint32_t k = pair_hits_[m];
    const auto [i, j] = pairs_[k];
    ContactPoint cp;
    touch(i, j, &cp);
    makeSphereContact(ctx, ContactKey::particlePair(i, j), i, j, true, cp, p.material[j], p.radius[j],
                      sphere[m]);
  }
}

// --------------------------------------------------- particles on shapes ----

void ContactGeneration::emitParticleShape(const StepContext& ctx, std::uint32_t s, std::uint32_t i,
                                          const ContactPoint* cps, int n, double eff_diameter,
                                          std::vector<SphereContact>& sphere,
                                          std::vector<BodyContact>& body) const {
  const Shape& shape = ctx.shapes[s];
  const std::uint32_t eb = ctx.entityOfBody(shape.body);
  const double r = ctx.particles.radius[i];
  for (int k = 0; k < n; ++k) {
    const ContactKey key = ContactKey::particleShape(s, i, k);
    if (ctx.bodies[shape.body].dynamic()) {
      body.push_back(makeBodyContact(ctx, i, eb, key, cps[k],
                                     ctx.materials.pair(ctx.particles.material[i], shape.material), r,
                                     eff_diameter, true));
    } else {
      sphere.emplace_back();
      makeSphereContact(ctx, key, i, eb, false, cps[k], shape.material, 0.0, sphere.back());
    }
  }
}

void ContactGeneration::particlesOnPlane(const StepContext& ctx, std::uint32_t s, const Pose& pose,
                                         std::vector<SphereContact>& sphere, std::vector<BodyContact>& body) {
  // Every particle against the plane, tested in parallel; the contacts are
  // then made in particle order.
  const Particles& p = ctx.particles;
  const std::size_t np = p.size();
  const PlaneGeom plane = worldPlane(ctx.shapes[s], pose);
  const bool b_dynamic = ctx.bodies[ctx.shapes[s].body].dynamic();
  // The hits' contact points are computed again where their contacts are
  // made rather than kept for every particle (56 bytes a particle; issue
  // #10's memory), as for the particle pairs.
  plane_hit_.resize(np);
  const std::int64_t n_i = static_cast<std::int64_t>(np);
#pragma omp parallel for schedule(static) num_threads(ctx.threads) if (n_i > kParallelMin)
  for (std::int64_t i = 0; i < n_i; ++i) {
    const double r = p.radius[i];
    ContactPoint cp;
    plane_hit_[i] = (ctx.sb.movable[i] || b_dynamic) && collideSpherePlane(p.x[i], r, plane, ctx.margin(r), &cp) > 0;
  }
  for (std::uint32_t i = 0; i < np; ++i) {
    if (!plane_hit_[i]) continue;
    const double r = p.radius[i];
    ContactPoint cp;
    collideSpherePlane(p.x[i], r, plane, ctx.margin(r), &cp);
    emitParticleShape(ctx, s, i, &cp, 1, 2.0 * r, sphere, body);
  }
}

void ContactGeneration::particlesOnShapes(const StepContext& ctx, std::vector<SphereContact>& sphere,
                                          std::vector<BodyContact>& body) {
  const Particles& p = ctx.particles;
  if (p.size() == 0) return;
  const double rmax = largestRadius(p);
  ContactPoint cps[kMaxPairContacts];
  for (std::uint32_t s = 0; s < ctx.shapes.size(); ++s) {
    const Shape& shape = ctx.shapes[s];
    if (!(shape.mask & 1u)) continue;  // particles are in group 1
    const Pose pose = ctx.bodies[shape.body].pose * shape.local;
    if (shape.type == ShapeType::Plane) {
      particlesOnPlane(ctx, s, pose, sphere, body);
      continue;
    }
    const bool b_dynamic = ctx.bodies[shape.body].dynamic();
    const ShapePairCollider& narrow = shapePairCollider(ShapeType::Sphere, shape.type);
    Aabb box = shapeBounds(shape, pose);
    box.lo.array() -= rmax + ctx.margin(rmax);
    box.hi.array() += rmax + ctx.margin(rmax);
    grid_.query(box, query_);
    for (std::uint32_t i : query_) {
      if (!ctx.sb.movable[i] && !b_dynamic) continue;
      const double r = p.radius[i];
      particle_sphere_.radius = r;
      Pose at;
      at.pos = p.x[i];
      // Two spheres take the smaller one's margin.
      const double m = ctx.margin(shape.type == ShapeType::Sphere ? std::min(r, shape.radius) : r);
      const int n = narrow.collide(particle_sphere_, at, shape, pose, m, cps);
      emitParticleShape(ctx, s, i, cps, n, narrow.size(particle_sphere_, shape).eff_diameter, sphere, body);
    }
  }
}

// ---------------------------------------------------------- shape pairs ----

bool ContactGeneration::joined(std::uint32_t body_a, std::uint32_t body_b) const {
  return std::binary_search(joined_.begin(), joined_.end(),
                            std::make_pair(std::min(body_a, body_b), std::max(body_a, body_b)));
}

void ContactGeneration::shapePairs(const StepContext& ctx, std::vector<BodyContact>& body) {
  const std::vector<Shape>& shapes = ctx.shapes;
  const std::vector<Body>& bodies = ctx.bodies;
  // Bodies joined by a joint do not collide with each other (by default).
  joined_.clear();
  if (ctx.settings.joints_disable_collision) {
    for (const Joint& j : ctx.joints) joined_.emplace_back(std::min(j.body_a, j.body_b), std::max(j.body_a, j.body_b));
    std::sort(joined_.begin(), joined_.end());
  }
  shape_poses_.resize(shapes.size());
  shape_bounds_.resize(shapes.size());
  for (std::size_t s = 0; s < shapes.size(); ++s) {
    shape_poses_[s] = bodies[shapes[s].body].pose * shapes[s].local;
    shape_bounds_[s] = shapeBounds(shapes[s], shape_poses_[s]);
  }
  // Broad phase over the shapes: an AABB tree (planes have unbounded boxes
  // and pair with everything). Pairs come sorted, so contacts keep an order.
  shape_tree_.build(shape_bounds_);
  shape_tree_.selfPairs(shape_pairs_);
  ContactPoint cps[kMaxPairContacts];
  for (const auto& [s1, s2] : shape_pairs_) {
    const Shape *A = &shapes[s1], *B = &shapes[s2];
    if (A->body == B->body || !shapesInteract(*A, *B)) continue;
    if (!bodies[A->body].dynamic() && !bodies[B->body].dynamic()) continue;
    if (joined(A->body, B->body)) continue;
    std::uint32_t ia = s1, ib = s2;
    // The table has each supported pair one way round (a sphere first, a
    // plane last); other pairs (box-box, cylinder-box, mesh-mesh, ...) are
    // not generated.
    const ShapePairCollider* narrow = &shapePairCollider(A->type, B->type);
    if (!*narrow) {
      narrow = &shapePairCollider(B->type, A->type);
      if (!*narrow) continue;
      std::swap(A, B);
      std::swap(ia, ib);
    }
    const double m = ctx.margin(std::max(0.05, A->type == ShapeType::Sphere ? A->radius : 0.05));
    const int n = narrow->collide(*A, shape_poses_[ia], *B, shape_poses_[ib], m, cps);
    const ContactSize size = narrow->size(*A, *B);
    const ContactMaterial& mat = ctx.materials.pair(A->material, B->material);
    for (int k = 0; k < n; ++k) {
      body.push_back(makeBodyContact(ctx, ctx.entityOfBody(A->body), ctx.entityOfBody(B->body),
                                     ContactKey::shapePair(ia, ib, k), cps[k], mat, size.rolling_radius,
                                     size.eff_diameter, A->type == ShapeType::Sphere));
    }
  }
  // Keys of shape pairs are not generated in ascending order when shapes
  // are swapped; sort that tail so warm starting can merge.
  auto first_bb = std::find_if(body.begin(), body.end(), [](const BodyContact& c) { return c.key.isShapePair(); });
  std::sort(first_bb, body.end(), [](const BodyContact& x, const BodyContact& y) { return x.key < y.key; });
}

std::size_t ContactGeneration::pairListBytes() const {
  return grid_.heapBytes() + heapBytes(pairs_) + heapBytes(pairs_x_) + heapBytes(pairs_r_) + heapBytes(movers_) +
         heapBytes(mover_flag_) + heapBytes(mover_pairs_) + heapBytes(merged_pairs_) + heapBytes(pair_valid_) +
         heapBytes(pair_hits_);
}

std::size_t ContactGeneration::otherBytes() const {
  return heapBytes(query_) + heapBytes(plane_hit_) + heapBytes(joined_) +
         heapBytes(shape_poses_) + heapBytes(shape_bounds_) + heapBytes(shape_pairs_);
}

}  // namespace berm_sim
