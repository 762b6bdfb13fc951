// Constraint rows of the joints. Small-angle rotation errors and the
// Jacobians below follow Lacoursiere 2007 (ch. 4, the standard joint set).
#include "berm_sim/core/joint.h"

#include <cmath>

#include "berm_sim/core/body.h"

namespace berm_sim {
namespace {

struct Frames {
  Vec3 pa, pb;     // anchor points in the world
  Mat3 ra, rb;     // joint frame axes in the world (columns)
  Vec3 xa, xb;     // centres of mass
  Quat qa, qb;     // joint frame orientations
};

Frames frames(const Joint& j, const Body& a, const Body& b) {
  Frames f;
  f.pa = a.pose.apply(j.frame_a.pos);
  f.pb = b.pose.apply(j.frame_b.pos);
  f.qa = a.pose.rot * j.frame_a.rot;
  f.qb = b.pose.rot * j.frame_b.rot;
  f.ra = f.qa.toRotationMatrix();
  f.rb = f.qb.toRotationMatrix();
  f.xa = a.pose.pos;
  f.xb = b.pose.pos;
  return f;
}

/// Rotation vector of B's frame relative to A's, in A's frame (small-angle
/// exact to second order: 2 vec(q) with q taken in the w >= 0 hemisphere).
Vec3 relativeRotation(const Frames& f) {
  Quat q = f.qa.conjugate() * f.qb;
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  return 2.0 * q.vec();
}

void setElasticity(JointRowSpec& r, const Elasticity& e, double ideal_damping_time) {
  if (std::isfinite(e.stiffness) && e.stiffness > 0.0) {
    r.compliance = 1.0 / e.stiffness;
    r.damping_time = e.damping / e.stiffness;
  } else {
    r.compliance = 0.0;
    r.damping_time = ideal_damping_time;
  }
}

/// Row holding the anchor distance along the world direction e (attached to
/// A). B's anchor is used as A's lever point so the rotation of e with A is
/// included in the Jacobian.
JointRowSpec linearRow(const Frames& f, const Vec3& e, double offset) {
  JointRowSpec r;
  r.la = -e;
  r.aa = -(f.pb - f.xa).cross(e);
  r.lb = e;
  r.ab = (f.pb - f.xb).cross(e);
  r.g = e.dot(f.pb - f.pa) - offset;
  return r;
}

/// Row holding the relative rotation about the world direction e.
JointRowSpec angularRow(const Vec3& e, double angle) {
  JointRowSpec r;
  r.la = Vec3::Zero();
  r.aa = -e;
  r.lb = Vec3::Zero();
  r.ab = e;
  r.g = angle;
  return r;
}

void addMotorAndLimit(const Joint& j, const JointRowSpec& free_row, double position, double ideal_tau,
                      std::vector<JointRowSpec>& out) {
  if (j.motor.enabled) {
    JointRowSpec r = free_row;
    r.holonomic = false;
    r.target = j.motor.target_speed;
    r.compliance = 0.0;
    r.damping_time = 0.0;
    r.lo = -j.motor.max_force;
    r.hi = j.motor.max_force;
    r.equality = false;
    out.push_back(r);
  }
  if (j.limit.enabled) {
    if (std::isfinite(j.limit.lower)) {
      JointRowSpec r = free_row;
      r.g = position - j.limit.lower;
      r.damping_time = ideal_tau;
      r.lo = 0.0;
      r.equality = false;
      out.push_back(r);
    }
    if (std::isfinite(j.limit.upper)) {
      JointRowSpec r = free_row;
      r.la = -r.la;
      r.aa = -r.aa;
      r.lb = -r.lb;
      r.ab = -r.ab;
      r.g = j.limit.upper - position;
      r.damping_time = ideal_tau;
      r.lo = 0.0;
      r.equality = false;
      out.push_back(r);
    }
  }
}

/// A velocity-level (Pfaffian) row, model.md section 1 with eps = tau = 0:
/// ideal gears; a finite max_torque bounds it (0: disengaged).
void pfaffian(JointRowSpec& r, const Joint& j) {
  r.holonomic = false;
  r.compliance = 0.0;
  r.damping_time = 0.0;
  r.lo = -j.max_torque;
  r.hi = j.max_torque;
  r.equality = std::isinf(j.max_torque);
}

}  // namespace

int jointEqualityRows(JointType type) {
  switch (type) {
    case JointType::Lock: return 6;
    case JointType::Hinge: return 5;
    case JointType::Prismatic: return 5;
    case JointType::Lock1D: return 1;
    case JointType::CompliantLock: return 6;
    case JointType::VelocityRatio: return 1;
    case JointType::VelocityCoupling: return 1;
  }
  return 0;
}

double jointPosition(const Joint& j, const Pose& pa, const Pose& pb) {
  const Quat qa = pa.rot * j.frame_a.rot;
  const Quat qb = pb.rot * j.frame_b.rot;
  if (j.type == JointType::Hinge) {
    Quat q = qa.conjugate() * qb;
    return 2.0 * std::atan2(q.z(), q.w());
  }
  const Vec3 d = pb.apply(j.frame_b.pos) - pa.apply(j.frame_a.pos);
  return (qa * Vec3::UnitZ()).dot(d);
}

void jointRows(const Joint& j, const Body& a, const Body& b, double tau,
               std::vector<JointRowSpec>& out, const Body* const* extra) {
  const Frames f = frames(j, a, b);
  const Vec3 ax = f.ra.col(0), ay = f.ra.col(1), az = f.ra.col(2);
  const Elasticity ideal{};
  auto push = [&](JointRowSpec r, const Elasticity& e) {
    setElasticity(r, e, tau);
    out.push_back(r);
  };

  switch (j.type) {
    case JointType::Lock:
    case JointType::CompliantLock: {
      const bool compliant = j.type == JointType::CompliantLock;
      const Vec3 rot = relativeRotation(f);
      for (int k = 0; k < 3; ++k) push(linearRow(f, f.ra.col(k), 0.0), compliant ? j.elasticity[k] : ideal);
      for (int k = 0; k < 3; ++k) push(angularRow(f.ra.col(k), rot[k]), compliant ? j.elasticity[3 + k] : ideal);
      break;
    }
    case JointType::Hinge: {
      for (int k = 0; k < 3; ++k) push(linearRow(f, f.ra.col(k), 0.0), ideal);
      // b_z must stay perpendicular to a_x and a_y: g = a_x . b_z, a_y . b_z,
      // with d/dt(a . b_z) = (w_b - w_a) . (b_z x a).
      const Vec3 bz = f.rb.col(2);
      for (const Vec3& e : {ax, ay}) {
        JointRowSpec r{};
        const Vec3 jac = bz.cross(e);
        r.la = Vec3::Zero();
        r.aa = -jac;
        r.lb = Vec3::Zero();
        r.ab = jac;
        r.g = e.dot(bz);
        push(r, ideal);
      }
      addMotorAndLimit(j, angularRow(az, 0.0), jointPosition(j, a.pose, b.pose), tau, out);
      break;
    }
    case JointType::Prismatic: {
      push(linearRow(f, ax, 0.0), ideal);
      push(linearRow(f, ay, 0.0), ideal);
      const Vec3 rot = relativeRotation(f);
      for (int k = 0; k < 3; ++k) push(angularRow(f.ra.col(k), rot[k]), ideal);
      addMotorAndLimit(j, linearRow(f, az, 0.0), jointPosition(j, a.pose, b.pose), tau, out);
      break;
    }
    case JointType::Lock1D:
      push(linearRow(f, az, j.rest_length), j.spring);
      break;
    case JointType::VelocityRatio: {
      JointRowSpec r;
      r.la = Vec3::Zero();
      r.aa = a.pose.rot * j.axis_a.normalized();
      r.lb = Vec3::Zero();
      r.ab = -j.ratio * (b.pose.rot * j.axis_b.normalized());
      pfaffian(r, j);
      out.push_back(r);
      break;
    }
    case JointType::VelocityCoupling: {
      // sum_i c_i w_i . axis_i = 0, a Pfaffian (velocity-level) constraint
      // (model.md section 1: eps = tau = 0, eta = 0).
      JointRowSpec r;
      r.la = Vec3::Zero();
      r.lb = Vec3::Zero();
      r.aa = Vec3::Zero();
      r.ab = Vec3::Zero();
      for (std::size_t i = 0; i < j.terms.size(); ++i) {
        const CouplingTerm& t = j.terms[i];
        const Body& body = i == 0 ? a : (i == 1 ? b : *extra[i - 2]);
        const Vec3 jac = t.coefficient * (body.pose.rot * t.axis.normalized());
        if (i == 0) {
          r.aa = jac;
        } else if (i == 1) {
          r.ab = jac;
        } else {
          r.extra_body[r.n_extra] = t.body;
          r.extra_ang[r.n_extra] = jac;
          ++r.n_extra;
        }
      }
      pfaffian(r, j);
      out.push_back(r);
      break;
    }
  }
}

}  // namespace berm_sim
