// Contact points made into SPOOK rows (contact_rows.h).
#include "berm_sim/core/contact_rows.h"

#include <algorithm>

namespace berm_sim {

SpookCoefficients contactSpook(const ContactMaterial& m, double eff_diameter, double depth,
                               const WorldSettings& settings) {
  const double h = settings.h;
  const double tau = m.damping_time_s > 0.0 ? m.damping_time_s : settings.contact_damping_steps * h;
  return SpookCoefficients::make(1.0 / hertzSecantStiffness(m, eff_diameter, std::max(depth, 0.0)), tau, h);
}

void makeSphereContact(const StepContext& ctx, ContactKey key, std::uint32_t a, std::uint32_t b_entity,
                       bool b_particle, const ContactPoint& cp, std::uint16_t mat_b, double rb_radius,
                       SphereContact& c) {
  const Particles& particles = ctx.particles;
  const SolverBodies& sb = ctx.sb;
  c = SphereContact{};
  c.a = a;
  c.b = b_entity;
  c.b_particle = b_particle;
  c.key = key;
  setSphereContactFrame(c, cp.normal);
  const double depth_half = 0.5 * std::max(cp.depth, 0.0);
  const double r_a = particles.radius[a];
  c.ra = roundCoefficient(r_a - depth_half);  // float-representable (SphereBatch)
  const double ima = sb.m[a].inv_mass, iia = sb.m[a].inv_inertia;
  double imb = 0.0, iib = 0.0, eff_d, r_eff;
  if (b_particle) {
    c.rb = roundCoefficient(rb_radius - depth_half);
    imb = sb.m[b_entity].inv_mass;
    iib = sb.m[b_entity].inv_inertia;
    eff_d = 1.0 / (0.5 / r_a + 0.5 / rb_radius);
    r_eff = r_a * rb_radius / (r_a + rb_radius);
  } else {
    const Body& body = ctx.bodies[b_entity - particles.size()];
    c.rb = 0.0;
    c.ub = body.pointVelocity(cp.point);
    c.wb = body.w;
    eff_d = 2.0 * r_a;
    r_eff = r_a;
  }
  const ContactMaterial& m = ctx.materials.pair(particles.material[a], mat_b);
  const SpookCoefficients k = contactSpook(m, eff_d, cp.depth, ctx.settings);
  c.sigma_n = roundCoefficient(k.sigma);
  c.upsilon = k.upsilon;
  c.rhs_n = k.a * cp.depth;  // -a g with the gap g = -depth (rounded in the SPOOK rhs pass)
  setSphereContactDiagonals(c, ima, iia, imb, iib, ctx.settings.friction_regularization);
  c.mu = roundCoefficient(m.friction);
  c.rolling_bound = iia + iib > 0.0 ? roundCoefficient(m.rolling * r_eff) : 0.0;
  c.spin_bound = iia + iib > 0.0 ? roundCoefficient(hertzSpinFrictionArm(m, eff_d, cp.depth)) : 0.0;
  c.restitution = m.restitution;
  c.depth = cp.depth;
}

BodyContact makeBodyContact(const StepContext& ctx, std::uint32_t ea, std::uint32_t eb, ContactKey key,
                            const ContactPoint& cp, const ContactMaterial& m, double rolling_radius,
                            double eff_d, bool sphere) {
  const SolverBodies& sb = ctx.sb;
  BodyContact c;
  c.a = ea;
  c.b = eb;
  c.key = key;
  c.n = cp.normal;
  orthonormalBasis(c.n, c.t1, c.t2);
  const std::size_t np = ctx.particles.size();
  auto centre = [&](std::uint32_t e) { return e < np ? ctx.particles.x[e] : ctx.bodies[e - np].pose.pos; };
  c.ra = cp.point - centre(ea);
  c.rb = cp.point - centre(eb);
  const Vec3 dirs[3] = {c.n, c.t1, c.t2};
  const bool ma = sb.movable[ea], mb = sb.movable[eb];
  c.inv_mass_a = ma ? sb.m[ea].inv_mass : 0.0;
  c.inv_mass_b = mb ? sb.m[eb].inv_mass : 0.0;
  double diag[kContactRows];
  for (int k = 0; k < kContactRows; ++k) {
    const Vec3 dir = k < 3 ? dirs[k] : dirs[(k - 2) % 3];  // rolling t1, t2; spin n
    c.ang_a[k] = k < 3 ? Vec3(c.ra.cross(dir)) : dir;
    c.ang_b[k] = k < 3 ? Vec3(c.rb.cross(dir)) : dir;
    c.resp_a[k] = ma ? sb.invInertiaTimes(ea, c.ang_a[k]) : Vec3::Zero();
    c.resp_b[k] = mb ? sb.invInertiaTimes(eb, c.ang_b[k]) : Vec3::Zero();
    diag[k] = c.ang_a[k].dot(c.resp_a[k]) + c.ang_b[k].dot(c.resp_b[k]);
    if (k < 3) diag[k] += c.inv_mass_a + c.inv_mass_b;
  }
  const SpookCoefficients sk = contactSpook(m, eff_d, cp.depth, ctx.settings);
  c.sigma[0] = sk.sigma;
  c.upsilon = sk.upsilon;
  c.rhs_n = sk.a * cp.depth;
  for (int k = 1; k < kContactRows; ++k) c.sigma[k] = ctx.settings.friction_regularization * diag[k];
  for (int k = 0; k < kContactRows; ++k) c.inv_d[k] = diag[k] + c.sigma[k] > 0.0 ? 1.0 / (diag[k] + c.sigma[k]) : 0.0;
  c.mu = m.friction;
  c.rolling_bound = m.rolling * rolling_radius;
  // Spin friction of the Hertz patch, for a sphere's point contact.
  c.spin_bound = sphere ? hertzSpinFrictionArm(m, eff_d, cp.depth) : 0.0;
  c.restitution = m.restitution;
  c.depth = cp.depth;
  return c;
}

}  // namespace berm_sim
