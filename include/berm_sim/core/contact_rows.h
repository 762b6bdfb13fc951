// A contact point made into the SPOOK rows the solvers take (model.md
// section 1): the normal row's compliance from the Hertz law's secant
// stiffness, its damping, the friction, rolling-resistance and spin bounds,
// and the rows' effective masses.
#pragma once

#include <cstdint>

#include "berm_sim/core/collide.h"
#include "berm_sim/core/contact_key.h"
#include "berm_sim/core/material.h"
#include "berm_sim/core/solver.h"
#include "berm_sim/core/spook.h"
#include "berm_sim/core/step_context.h"

namespace berm_sim {

/// SPOOK coefficients of a contact's normal row: compliance 1 / k_secant at
/// the overlap (Hertz, hertzSecantStiffness), damping time the pair's
/// damping_time_s or contact_damping_steps x h.
SpookCoefficients contactSpook(const ContactMaterial& m, double eff_diameter, double depth,
                               const WorldSettings& settings);

/// Particle a on particle b (b_particle) or on a static or kinematic shape's
/// body, entity b_entity; rb_radius: b's radius (particles only), mat_b: b's
/// material. Writes all of `out`.
void makeSphereContact(const StepContext& ctx, ContactKey key, std::uint32_t a, std::uint32_t b_entity,
                       bool b_particle, const ContactPoint& cp, std::uint16_t mat_b, double rb_radius,
                       SphereContact& out);

/// A contact with a dynamic body on either side, entities ea and eb;
/// rolling_radius for the rolling bound, eff_diameter for the Hertz law,
/// sphere: a is a sphere (a point contact with spin friction).
BodyContact makeBodyContact(const StepContext& ctx, std::uint32_t ea, std::uint32_t eb, ContactKey key,
                            const ContactPoint& cp, const ContactMaterial& m, double rolling_radius,
                            double eff_diameter, bool sphere);

}  // namespace berm_sim
