// Statistics of one step (World::stats()): data for callers, the ROS node
// and the benchmarks, not log lines.
#pragma once

#include <cstdint>

#include "berm_sim/core/solver.h"

namespace berm_sim {

/// Wall time of each stage of a step [s] (World::step's order). Summed over
/// steps (operator+=) they are the run's profile (`berm_sim run --profile`).
struct StageTimes {
  double prepare = 0.0;      // kinetic energy, sleeping, the solver's body copies
  double collide = 0.0;      // broad and narrow phase, contact generation
  double rows = 0.0;         // joint rows
  double impact = 0.0;       // the impact stage
  double forces = 0.0;       // SPOOK right-hand sides, external forces
  double warm_start = 0.0;   // looking up and applying the stored impulses
  double colouring = 0.0;    // contact colouring and packing into batches
  double direct = 0.0;       // the joints' direct solve: assembly, factorisation, solves
  double sweeps = 0.0;       // the main stage's iterations less the direct solves
  double integrate = 0.0;    // impulses read back, integration, storing impulses, checks
  StageTimes& operator+=(const StageTimes& o) {
    prepare += o.prepare;
    collide += o.collide;
    rows += o.rows;
    impact += o.impact;
    forces += o.forces;
    warm_start += o.warm_start;
    colouring += o.colouring;
    direct += o.direct;
    sweeps += o.sweeps;
    integrate += o.integrate;
    return *this;
  }
  double total() const {
    return prepare + collide + rows + impact + forces + warm_start + colouring + direct + sweeps + integrate;
  }
};

/// Per-step statistics (data for callers, the ROS node and benchmarks).
struct StepStats {
  std::uint64_t step = 0;
  SolverStats solve;
  SolverStats impact;
  int impact_substages = 0;
  std::uint32_t impacts = 0;
  std::uint32_t warm_started = 0;
  double max_penetration = 0.0;  // [m]
  std::uint32_t sleeping = 0;    // frozen particles (Settings::sleep_speed)
  bool pairs_rebuilt = false;    // the particle grid and candidate pairs were rebuilt (or updated) this step
  /// The update was partial: the pairs of this many particles (those that
  /// moved more than half the skin) were found again; 0: a full rebuild or none.
  std::uint32_t pairs_movers = 0;
  std::uint32_t candidate_pairs = 0;  // particle pairs tested exactly this step
  double kinetic_energy = 0.0;   // [J]
  double wall_collide_s = 0.0;  // contact generation [s]
  double wall_solve_s = 0.0;    // rows, impact stage, warm start and solve [s]
  double wall_iterate_s = 0.0;  // the main solver's iterations alone [s]
  double wall_total_s = 0.0;
  int threads = 1;              // threads this step ran on (Settings::adaptive_threads)
  StageTimes stages;            // wall_total_s by stage
};

}  // namespace berm_sim
