// Narrow-phase contact generation between primitive shapes.
//
// Conventions (all functions):
//  - Shape A is the first argument, B the second.
//  - ContactPoint::normal is a unit vector pointing from B towards A: moving A
//    along +normal separates the pair.
//  - ContactPoint::depth is the penetration (>0 overlapping); a contact is also
//    reported for a small separation up to `margin` (depth down to -margin),
//    which keeps resting contacts alive from step to step.
//  - ContactPoint::point is the midpoint between the two surfaces' closest
//    points, in world coordinates.
//  - Cylinders and boxes are given by a world Pose; a cylinder's axis is its
//    local z axis, centred at the pose origin, extending +-half_height.
//  - Functions return the number of contacts written to `out` (0 = none).
#pragma once

#include <vector>

#include "berm_sim/core/math.h"

namespace berm_sim {

struct ContactPoint {
  Vec3 point = Vec3::Zero();
  Vec3 normal = Vec3::UnitZ();
  double depth = 0.0;
};

/// Infinite plane {x : normal . x = offset}; solid half-space below it.
struct PlaneGeom {
  Vec3 normal = Vec3::UnitZ();
  double offset = 0.0;
};

int collideSphereSphere(const Vec3& ca, double ra, const Vec3& cb, double rb, double margin,
                        ContactPoint* out);
int collideSpherePlane(const Vec3& c, double r, const PlaneGeom& plane, double margin,
                       ContactPoint* out);
int collideSphereBox(const Vec3& c, double r, const Pose& box, const Vec3& half_extents,
                     double margin, ContactPoint* out);
int collideSphereCylinder(const Vec3& c, double r, const Pose& cyl, double radius,
                          double half_height, double margin, ContactPoint* out);
/// Cylinder (A) on a plane (B): up to 4 points on the rim (2 when the axis is
/// parallel to the plane, 1 on an edge, 4 when standing flat), deepest first.
int collideCylinderPlane(const Pose& cyl, double radius, double half_height,
                         const PlaneGeom& plane, double margin, ContactPoint out[4]);
/// Box (A) on a plane (B): up to 8 vertex contacts, in vertex order.
int collideBoxPlane(const Pose& box, const Vec3& half_extents, const PlaneGeom& plane,
                    double margin, ContactPoint out[8]);

}  // namespace berm_sim
