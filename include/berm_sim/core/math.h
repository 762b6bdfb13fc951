// Basic linear-algebra types of the physics core (Eigen, double precision).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace berm_sim {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;

/// Rigid transform: x_world = rot * x_local + pos.
struct Pose {
  Vec3 pos = Vec3::Zero();
  Quat rot = Quat::Identity();

  Vec3 apply(const Vec3& local) const { return rot * local + pos; }
  Vec3 applyInverse(const Vec3& world) const { return rot.conjugate() * (world - pos); }
  Pose operator*(const Pose& o) const { return Pose{rot * o.pos + pos, rot * o.rot}; }
  Pose inverse() const {
    Quat ci = rot.conjugate();
    return Pose{-(ci * pos), ci};
  }
};

/// Skew-symmetric cross-product matrix: skew(a) * b == a.cross(b).
inline Mat3 skew(const Vec3& a) {
  Mat3 m;
  m << 0, -a.z(), a.y(), a.z(), 0, -a.x(), -a.y(), a.x(), 0;
  return m;
}

/// Two unit vectors t1, t2 completing n to a right-handed orthonormal basis.
inline void orthonormalBasis(const Vec3& n, Vec3& t1, Vec3& t2) {
  // Frisvad-style choice on the largest component keeps the basis continuous
  // for the common near-vertical normals. Selected component by component
  // (no branch: contact normals in a pile point every way, and a
  // mispredicted branch cost more than the arithmetic).
  const bool x_large = std::abs(n.x()) > 0.57735;
  const Vec3 u(x_large ? n.y() : 0.0, x_large ? -n.x() : n.z(), x_large ? 0.0 : -n.y());
  t1 = u.normalized();
  t2 = n.cross(t1);
}

/// Axis-aligned bounding box.
struct Aabb {
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 hi = Vec3::Constant(-std::numeric_limits<double>::infinity());

  void grow(const Vec3& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  void grow(const Aabb& b) {
    lo = lo.cwiseMin(b.lo);
    hi = hi.cwiseMax(b.hi);
  }
  bool overlaps(const Aabb& b) const {
    return (lo.array() <= b.hi.array()).all() && (b.lo.array() <= hi.array()).all();
  }
  bool valid() const { return (lo.array() <= hi.array()).all(); }
  Vec3 center() const { return 0.5 * (lo + hi); }
  Vec3 extent() const { return hi - lo; }
};

}  // namespace berm_sim
