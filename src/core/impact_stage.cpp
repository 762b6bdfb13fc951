// The impact stage (impact_stage.h; model.md section 1).
#include "berm_sim/core/impact_stage.h"
#include "berm_sim/core/memory_use.h"

#include <algorithm>
#include <iterator>

#include "berm_sim/core/step_context.h"

namespace berm_sim {
namespace {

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

void ImpactStage::collectImpacts(const WorldSettings& settings, const SolverBodies& sb,
                                 const std::vector<SphereContact>& sphere, const std::vector<BodyContact>& body,
                                 bool first, int threads) {
  const double vi = settings.impact_velocity;
  const double h = settings.h;
  // Contacts with a dynamic body (the tyres, the truck's body: Table 7's
  // 1e8 N/m^2) are impacts only at their onset (impact_onset_only). The
  // warm start has restored last step's impulses (World::step): a positive
  // normal one means the contact was already pushing.
  const bool onset = settings.impact_onset_only;
  sphere_.clear();
  sphere_index_.clear();
  // Which contacts are impacts (in parallel), then the impacts in order.
  const std::int64_t nc = static_cast<std::int64_t>(sphere.size());
  sphere_flag_.resize(nc);
#pragma omp parallel for schedule(static) num_threads(threads) if (nc > kParallelMin)
  for (std::int64_t i = 0; i < nc; ++i) {
    const SphereContact& c = sphere[i];
    if (!first && !moved_[c.a] && !(c.b_particle && moved_[c.b])) {
      sphere_flag_[i] = 0;
      continue;
    }
    const double un = normalVelocity(c, sb);
    sphere_flag_[i] = un < -vi && reachesContact(un, c.depth, c.upsilon, h);
  }
  for (std::uint32_t i = 0; i < sphere.size(); ++i) {
    if (!sphere_flag_[i]) continue;
    const SphereContact& c = sphere[i];
    SphereContact ic = c;
    std::fill(std::begin(ic.lambda), std::end(ic.lambda), 0.0);
    ic.rhs_n = -c.restitution * normalVelocity(c, sb);
    ic.dn = c.dn - c.sigma_n;  // Newton's law, no compliance
    ic.inv_dn = 1.0 / ic.dn;
    ic.sigma_n = 0.0;
    sphere_index_.push_back(i);
    sphere_.push_back(ic);
  }
  body_.clear();
  body_index_.clear();
  for (std::uint32_t i = 0; i < body.size(); ++i) {
    const BodyContact& c = body[i];
    const double un = normalVelocity(c, sb);
    if (un < -vi && reachesContact(un, c.depth, c.upsilon, h) && !(onset && c.lambda[0] > 0.0)) {
      BodyContact ic = c;
      std::fill(std::begin(ic.lambda), std::end(ic.lambda), 0.0);
      ic.rhs_n = -c.restitution * un;
      ic.inv_d[0] = 1.0 / (1.0 / c.inv_d[0] - c.sigma[0]);
      ic.sigma[0] = 0.0;
      body_index_.push_back(i);
      body_.push_back(ic);
    }
  }
}

void ImpactStage::markMoved(std::uint32_t num_particles) {
  if (moved_.size() != num_particles) {
    moved_.assign(num_particles, 0);
  } else {
    for (std::uint32_t e : moved_list_) moved_[e] = 0;
  }
  moved_list_.clear();
  auto mark = [&](std::uint32_t e) {
    if (e < num_particles && !moved_[e]) {
      moved_[e] = 1;
      moved_list_.push_back(e);
    }
  };
  for (const SphereContact& c : sphere_) {
    mark(c.a);
    if (c.b_particle) mark(c.b);
  }
  for (const BodyContact& c : body_) {
    mark(c.a);
    mark(c.b);
  }
}

void ImpactStage::holdJoints(const WorldSettings& settings, const std::vector<JointRow>& joint_rows,
                             std::uint32_t num_equality_rows) {
  rows_.clear();
  for (std::uint32_t k = 0; k < num_equality_rows; ++k) {
    // Ideal joints hold at velocity level through the impact. Compliant
    // rows (suspension springs, tyre deflection) either take no impulse (a
    // finite stiffness needs a finite deflection, i.e. time, to build up
    // force) or are held like the ideal ones (WorldSettings).
    if (joint_rows[k].compliant && !settings.impact_holds_compliant) continue;
    JointRow r = joint_rows[k];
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
    rows_.push_back(r);
  }
}

void ImpactStage::run(const WorldSettings& settings, SolverBodies& sb, std::vector<SphereContact>& sphere,
                      std::vector<BodyContact>& body, const std::vector<JointRow>& joint_rows,
                      std::uint32_t num_equality_rows, int threads, StepStats& stats) {
  // Sequential sub-stages: each solves Newton's law for the contacts
  // approaching faster than the impact velocity. A contact that starts
  // approaching because of an earlier sub-stage (the next ball of a Newton's
  // cradle) is an impact of the next sub-stage, so an impulse crosses a
  // chain within one step.
  int stage = 0;
  for (; stage < settings.impact_substages; ++stage) {
    collectImpacts(settings, sb, sphere, body, stage == 0, threads);
    if (sphere_.empty() && body_.empty()) break;
    // The joints take part only when a body is hit.
    rows_.clear();
    if (!body_.empty()) holdJoints(settings, joint_rows, num_equality_rows);
    problem_.bodies = &sb;
    problem_.joint_rows = &rows_;
    problem_.num_equality_rows = static_cast<std::uint32_t>(rows_.size());
    problem_.body_contacts = &body_;
    // Many impacts (a falling fill, a flowing pile: hundreds of thousands in
    // a 700,000-particle berm's fill) are swept as the main stage sweeps its
    // contacts, in colours of batches, in parallel; their Newton right-hand
    // side and diagonal are rounded to float as the batches store them.
    const bool batched = sphere_.size() >= kBatchedImpacts;
    if (batched) {
      for (SphereContact& c : sphere_) {
        c.rhs_n = roundCoefficient(c.rhs_n);
        c.inv_dn = roundCoefficient(c.inv_dn);
      }
      colouring_.colour(sphere_, sb, problem_);
      colouring_.pack(sphere_, problem_, threads);
      problem_.sphere_friction_regularization = settings.friction_regularization;
    } else {
      problem_.batch_begin.clear();
      problem_.parallel_colors = 0;
      problem_.sphere_batches = nullptr;
      problem_.sphere_body_lanes = nullptr;
      problem_.sphere_contacts = &sphere_;
    }
    SolverSettings s;
    s.max_iterations = settings.impact_iterations;
    s.tolerance = settings.tolerance;
    s.threads = batched ? threads : 1;
    stats.impact = solver_.solve(problem_, s);
    stats.impacts += static_cast<std::uint32_t>(sphere_.size() + body_.size());
    for (std::uint32_t k : sphere_index_) sphere[k].impacting = 1;
    for (std::uint32_t k : body_index_) body[k].impacting = 1;
    markMoved(sb.num_particles);
  }
  stats.impact_substages = stage;
}

std::size_t ImpactStage::heapBytes() const {
  using berm_sim::heapBytes;
  return heapBytes(sphere_flag_) + heapBytes(moved_) + heapBytes(moved_list_) + heapBytes(sphere_index_) + heapBytes(sphere_) + heapBytes(body_index_) +
         heapBytes(body_) + heapBytes(rows_) + colouring_.heapBytes() + heapBytes(problem_.batch_begin);
}

}  // namespace berm_sim
