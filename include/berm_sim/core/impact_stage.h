// The impact stage (model.md section 1): before the main solve, Newton's
// impact law G v+ = -e G v- for the contacts that approach faster than
// WorldSettings::impact_velocity, in sequential sub-stages, with the ideal
// joints held at velocity level. It changes the velocities and marks the
// impacting contacts; the stage owns its scratch and its solver.
#pragma once

#include <cstdint>
#include <vector>

#include "berm_sim/core/contact_colouring.h"
#include "berm_sim/core/solver.h"
#include "berm_sim/core/step_stats.h"
#include "berm_sim/core/world_settings.h"

namespace berm_sim {

class ImpactStage {
 public:
  /// Runs the sub-stages on the velocities in `sb`; joint_rows: the step's,
  /// the first num_equality_rows of them equality rows. Sets contacts'
  /// `impacting`, and stats.impact, impacts and impact_substages.
  void run(const WorldSettings& settings, SolverBodies& sb, std::vector<SphereContact>& sphere,
           std::vector<BodyContact>& body, const std::vector<JointRow>& joint_rows,
           std::uint32_t num_equality_rows, int threads, StepStats& stats);
  /// Heap bytes held (memory_use.h).
  std::size_t heapBytes() const;

 private:
  /// The impacts of one sub-stage into sphere_/body_ (zero impulses, Newton's
  /// right-hand side, no compliance on the normal row). After the first
  /// sub-stage (`first` false) only the sphere contacts on a particle that
  /// the previous sub-stage moved are tested: any other one approaches as it
  /// did when it was last tested, and was not an impact then.
  void collectImpacts(const WorldSettings& settings, const SolverBodies& sb, const std::vector<SphereContact>& sphere,
                      const std::vector<BodyContact>& body, bool first, int threads);
  /// Marks the particles the sub-stage's impacts move (moved_), unmarking
  /// the previous sub-stage's.
  void markMoved(std::uint32_t num_particles);
  /// The equality joint rows held at velocity level (G v+ = 0) through the
  /// impact, into rows_.
  void holdJoints(const WorldSettings& settings, const std::vector<JointRow>& joint_rows,
                  std::uint32_t num_equality_rows);

  std::vector<std::uint8_t> sphere_flag_;    // (sphere contacts) an impact in this sub-stage
  std::vector<std::uint8_t> moved_;          // (particles) moved by the last sub-stage's impacts
  std::vector<std::uint32_t> moved_list_;    // ... the marked ones
  std::vector<std::uint32_t> sphere_index_;  // the impacting sphere contacts
  std::vector<SphereContact> sphere_;        // ... as impact rows
  std::vector<std::uint32_t> body_index_;    // the impacting body contacts
  std::vector<BodyContact> body_;            // ... as impact rows
  std::vector<JointRow> rows_;               // the held joint rows
  /// A sub-stage with at least this many sphere impacts is coloured and
  /// packed like the main stage and swept in parallel; fewer are swept one
  /// by one. A count, not the thread count, decides: the same bits for any.
  static constexpr std::size_t kBatchedImpacts = 4096;
  ContactColouring colouring_;               // the batched sub-stages' colours and batches
  SolverProblem problem_;
  HybridSolver solver_;
};

}  // namespace berm_sim
