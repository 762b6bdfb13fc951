// The step's first stage: contact generation from the positions at the start
// of the step. The particle pairs come from a Verlet list over the particle
// grid (WorldSettings::pair_skin), particles on shapes from grid queries,
// shape pairs from an AABB tree; each pair's narrow phase is looked up in
// the shape-pair table (shape_pair_table.h). The stage owns its scratch,
// reused from step to step, so that a steady step allocates nothing.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "berm_sim/core/broadphase_grid.h"
#include "berm_sim/core/collide.h"
#include "berm_sim/core/solver.h"
#include "berm_sim/core/step_context.h"
#include "berm_sim/core/step_stats.h"
#include "berm_sim/core/trimesh.h"

namespace berm_sim {

class ContactGeneration {
 public:
  /// Replaces `sphere` with the particle pairs' contacts (the first
  /// numParticlePairs(), in key order) followed by the particles' contacts
  /// with static and kinematic shapes, and `body` with every contact that
  /// has a dynamic body on a side (particle-shape, then shape-shape sorted
  /// by key). Sets stats.pairs_rebuilt and stats.candidate_pairs.
  void run(const StepContext& ctx, std::vector<SphereContact>& sphere, std::vector<BodyContact>& body,
           StepStats& stats);
  std::uint32_t numParticlePairs() const { return num_particle_pairs_; }
  /// Heap bytes held: the particle-pair part (Verlet list, grid, scratch) and the rest.
  std::size_t pairListBytes() const;
  std::size_t otherBytes() const;

 private:
  void particlePairs(const StepContext& ctx, std::vector<SphereContact>& sphere, StepStats& stats);
  /// What the Verlet list needs this step: nothing, new pairs for the
  /// particles that moved more than half the skin (listed in movers_), or a
  /// full rebuild (a setting, a radius or the count changed, more than a
  /// quarter of the particles moved, or the automatic skin is off by 2-4x).
  enum class PairListNeed { kNothing, kMovers, kRebuild };
  PairListNeed pairListNeed(const StepContext& ctx, double grid_margin);
  double automaticSkin(const StepContext& ctx) const;
  void rebuildPairList(const StepContext& ctx, double grid_margin);
  /// The partial update: the movers' reference positions become their
  /// current ones, the grid is rebuilt on the reference positions, the
  /// movers' pairs are dropped and found again (pairs within their reach +
  /// 1.5 skins, since a partner may already be half a skin off its own
  /// reference), and the list stays sorted.
  void updateMovers(const StepContext& ctx, double grid_margin);
  void particlesOnShapes(const StepContext& ctx, std::vector<SphereContact>& sphere, std::vector<BodyContact>& body);
  void particlesOnPlane(const StepContext& ctx, std::uint32_t s, const Pose& pose,
                        std::vector<SphereContact>& sphere, std::vector<BodyContact>& body);
  void shapePairs(const StepContext& ctx, std::vector<BodyContact>& body);
  bool joined(std::uint32_t body_a, std::uint32_t body_b) const;
  /// Particle i's n contacts cps[0, n) with shape s: sphere contacts if
  /// the shape's body is not dynamic, else body contacts.
  void emitParticleShape(const StepContext& ctx, std::uint32_t s, std::uint32_t i, const ContactPoint* cps, int n,
                         double eff_diameter, std::vector<SphereContact>& sphere,
                         std::vector<BodyContact>& body) const;

  std::uint32_t num_particle_pairs_ = 0;
  // Particle pairs (Verlet list, WorldSettings::pair_skin).
  ParticleGrid grid_;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs_;  // candidate pairs, sorted
  std::vector<Vec3> pairs_x_;    // (particles) centres when pairs_ and grid_ were built
  std::vector<double> pairs_r_;  // (particles) ... and radii
  double pairs_margin_ = -1.0, pairs_skin_ = -1.0, pairs_setting_ = -2.0, pairs_cell_ = -1.0;  // ... and settings
  std::vector<std::uint32_t> movers_;       // updateMovers: particles beyond half the skin, ascending
  std::vector<std::uint8_t> mover_flag_;    // (particles) ... flagged (all zero between steps)
  std::vector<std::pair<std::uint32_t, std::uint32_t>> mover_pairs_, merged_pairs_;  // scratch
  std::vector<std::uint8_t> pair_valid_;  // (candidate pairs) the pair touches
  std::vector<std::uint32_t> pair_hits_;  // the touching candidates, in pair order
  // Particles on shapes.
  std::vector<std::uint32_t> query_;     // particles near a shape
  std::vector<std::uint8_t> plane_hit_;  // (particles) touches the plane being tested
  Shape particle_sphere_;                // a particle as a sphere shape, for the pair table
  // Shape pairs.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> joined_;  // bodies joined by a joint (a < b), sorted
  std::vector<Pose> shape_poses_;   // (shapes) world poses
  std::vector<Aabb> shape_bounds_;  // (shapes) world bounds
  AabbTree shape_tree_;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> shape_pairs_;  // overlapping bounds, sorted
};

}  // namespace berm_sim
