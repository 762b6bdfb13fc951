// What the stages of a step read: the model, the settings and the step's
// solver bodies (World::step builds one per step and hands it to each stage).
#pragma once

#include <cstdint>
#include <vector>

#include "berm_sim/core/body.h"
#include "berm_sim/core/joint.h"
#include "berm_sim/core/material.h"
#include "berm_sim/core/particles.h"
#include "berm_sim/core/solver.h"
#include "berm_sim/core/world_settings.h"

namespace berm_sim {

/// Loops over [0, n) that are worth threads only for many items: below this,
/// the parallel region costs more than it saves.
constexpr std::int64_t kParallelMin = 4096;

struct StepContext {
  const WorldSettings& settings;
  const MaterialTable& materials;
  const Particles& particles;
  const std::vector<Body>& bodies;
  const std::vector<Shape>& shapes;
  const std::vector<Joint>& joints;
  const SolverBodies& sb;  // velocities and inverse masses at the start of the step
  int threads;             // threads of this step

  /// Contact margin for a contact of radius r [m] (WorldSettings).
  double margin(double r) const { return settings.contact_margin + settings.margin_per_radius * r; }
  std::uint32_t entityOfBody(std::uint32_t b) const { return static_cast<std::uint32_t>(particles.size()) + b; }
};

}  // namespace berm_sim
