// The narrow phase by pair of primitive types (shape_pair_table.h).
#include "berm_sim/core/shape_pair_table.h"

#include <array>

#include "berm_sim/core/trimesh.h"

namespace berm_sim {

PlaneGeom worldPlane(const Shape& s, const Pose& pose) {
  PlaneGeom p;
  p.normal = (pose.rot * s.plane.normal).normalized();
  p.offset = s.plane.offset + p.normal.dot(pose.pos);
  return p;
}

namespace {

int sphereSphere(const Shape& a, const Pose& pa, const Shape& b, const Pose& pb, double m, ContactPoint* out) {
  return collideSphereSphere(pa.pos, a.radius, pb.pos, b.radius, m, out);
}
int sphereBox(const Shape& a, const Pose& pa, const Shape& b, const Pose& pb, double m, ContactPoint* out) {
  return collideSphereBox(pa.pos, a.radius, pb, b.half_extents, m, out);
}
int sphereCylinder(const Shape& a, const Pose& pa, const Shape& b, const Pose& pb, double m, ContactPoint* out) {
  return collideSphereCylinder(pa.pos, a.radius, pb, b.radius, b.half_height, m, out);
}
int sphereMesh(const Shape& a, const Pose& pa, const Shape& b, const Pose& pb, double m, ContactPoint* out) {
  return b.mesh->collideSphere(pa.pos, a.radius, pb, m, out, kMaxPairContacts);
}
int spherePlane(const Shape& a, const Pose& pa, const Shape& b, const Pose& pb, double m, ContactPoint* out) {
  return collideSpherePlane(pa.pos, a.radius, worldPlane(b, pb), m, out);
}
int boxPlane(const Shape& a, const Pose& pa, const Shape& b, const Pose& pb, double m, ContactPoint* out) {
  return collideBoxPlane(pa, a.half_extents, worldPlane(b, pb), m, out);
}
int cylinderPlane(const Shape& a, const Pose& pa, const Shape& b, const Pose& pb, double m, ContactPoint* out) {
  return collideCylinderPlane(pa, a.radius, a.half_height, worldPlane(b, pb), m, out);
}

// A sphere's point contact rolls on its radius; against another sphere its
// Hertz diameter is the pair's, 1 / (1/(2 r_a) + 1/(2 r_b)).
ContactSize sphereOnAny(const Shape& a, const Shape&) { return {a.radius, 2.0 * a.radius}; }
ContactSize sphereOnSphere(const Shape& a, const Shape& b) {
  return {a.radius, 1.0 / (0.5 / a.radius + 0.5 / b.radius)};
}
ContactSize boxOnPlane(const Shape& a, const Shape&) { return {0.0, 2.0 * a.half_extents.minCoeff()}; }
ContactSize cylinderOnPlane(const Shape& a, const Shape&) { return {a.radius, 2.0 * a.radius}; }

constexpr int kTypes = 5;  // ShapeType's values
using Table = std::array<std::array<ShapePairCollider, kTypes>, kTypes>;

Table makeTable() {
  Table t{};
  auto set = [&t](ShapeType a, ShapeType b, auto collide, auto size) {
    t[static_cast<int>(a)][static_cast<int>(b)] = ShapePairCollider{collide, size};
  };
  using T = ShapeType;
  set(T::Sphere, T::Sphere, sphereSphere, sphereOnSphere);
  set(T::Sphere, T::Box, sphereBox, sphereOnAny);
  set(T::Sphere, T::Cylinder, sphereCylinder, sphereOnAny);
  set(T::Sphere, T::Mesh, sphereMesh, sphereOnAny);
  set(T::Sphere, T::Plane, spherePlane, sphereOnAny);
  set(T::Box, T::Plane, boxPlane, boxOnPlane);
  set(T::Cylinder, T::Plane, cylinderPlane, cylinderOnPlane);
  return t;
}

}  // namespace

const ShapePairCollider& shapePairCollider(ShapeType a, ShapeType b) {
  static const Table table = makeTable();
  return table[static_cast<int>(a)][static_cast<int>(b)];
}

}  // namespace berm_sim
