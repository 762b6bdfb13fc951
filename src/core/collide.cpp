// Narrow-phase contact generation between primitive shapes (see collide.h for
// the sign and frame conventions shared by every function here).
#include "berm_sim/core/collide.h"

#include <algorithm>
#include <cmath>

namespace berm_sim {
namespace {

// Below this the direction between two points is numerically meaningless, so
// callers fall back to a feature normal instead of normalising noise.
constexpr double kTinyLength = 1e-12;

bool withinMargin(double depth, double margin) { return depth >= -margin; }

// Plane normals arrive from user configuration; normalising here keeps depths
// in length units even if a caller passes a non-unit normal.
void unitPlane(const PlaneGeom& plane, Vec3& normal, double& offset) {
  const double len = plane.normal.norm();
  normal = plane.normal / len;
  offset = plane.offset / len;
}

// Shared tail of every sphere-vs-convex test done in the convex shape's local
// frame: `surface` is the closest point on the shape, `normal_local` the
// unit direction from the shape towards the sphere centre.
int emitSphereContact(const Pose& frame, const Vec3& centre_local, double r,
                      const Vec3& surface, const Vec3& normal_local, double depth, double margin,
                      ContactPoint* out) {
  if (!withinMargin(depth, margin)) return 0;
  const Vec3 sphere_surface = centre_local - r * normal_local;
  out->point = frame.apply(0.5 * (surface + sphere_surface));
  out->normal = frame.rot * normal_local;
  out->depth = depth;
  return 1;
}

// Plane contact for a point of a solid A lying (nearly) on the plane.
void planePointContact(const Vec3& x, const Vec3& n, double offset, ContactPoint& c) {
  c.depth = offset - n.dot(x);
  c.normal = n;
  // x is on A's surface, x + depth*n its projection onto the plane.
  c.point = x + 0.5 * c.depth * n;
}

}  // namespace

int collideSphereSphere(const Vec3& ca, double ra, const Vec3& cb, double rb, double margin,
                        ContactPoint* out) {
  const Vec3 d = ca - cb;
  const double dist2 = d.squaredNorm();
  const double reach = ra + rb + margin;
  if (dist2 > reach * reach) return 0;  // cheap reject before the sqrt
  const double dist = std::sqrt(dist2);
  const double depth = ra + rb - dist;
  if (!withinMargin(depth, margin)) return 0;
  // Concentric spheres have no preferred direction; +z is arbitrary but
  // deterministic, which matters more for reproducible runs.
  const Vec3 n = dist > kTinyLength ? Vec3(d / dist) : Vec3::UnitZ();
  out->normal = n;
  out->depth = depth;
  out->point = 0.5 * ((ca - ra * n) + (cb + rb * n));
  return 1;
}

int collideSpherePlane(const Vec3& c, double r, const PlaneGeom& plane, double margin,
                       ContactPoint* out) {
  Vec3 n;
  double offset;
  unitPlane(plane, n, offset);
  const double height = n.dot(c) - offset;  // signed distance of the centre
  const double depth = r - height;
  if (!withinMargin(depth, margin)) return 0;
  out->normal = n;
  out->depth = depth;
  // Midpoint of the sphere's lowest point (height - r) and the plane (0).
  out->point = c - 0.5 * (height + r) * n;
  return 1;
}

int collideSphereBox(const Vec3& c, double r, const Pose& box, const Vec3& half_extents,
                     double margin, ContactPoint* out) {
  const Vec3 p = box.applyInverse(c);
  const Vec3 clamped = p.cwiseMax(-half_extents).cwiseMin(half_extents);
  const Vec3 d = p - clamped;
  const double dist2 = d.squaredNorm();
  if (dist2 > 0.0) {
    // Centre outside: the clamp already selected face, edge or corner.
    const double reach = r + margin;
    if (dist2 > reach * reach) return 0;
    const double dist = std::sqrt(dist2);
    return emitSphereContact(box, p, r, clamped, d / dist, r - dist, margin, out);
  }

  // Centre inside (or exactly on the surface): leave through the face that
  // needs the least travel, so a deeply tunnelled sphere is pushed out the
  // nearest way instead of through the far side.
  int axis = 0;
  double least = half_extents.x() - std::abs(p.x());
  for (int i = 1; i < 3; ++i) {
    const double room = half_extents[i] - std::abs(p[i]);
    if (room < least) {
      least = room;
      axis = i;
    }
  }
  const double side = p[axis] >= 0.0 ? 1.0 : -1.0;
  Vec3 n = Vec3::Zero();
  n[axis] = side;
  Vec3 surface = p;
  surface[axis] = side * half_extents[axis];
  return emitSphereContact(box, p, r, surface, n, r + least, margin, out);
}

int collideSphereCylinder(const Vec3& c, double r, const Pose& cyl, double radius,
                          double half_height, double margin, ContactPoint* out) {
  const Vec3 p = cyl.applyInverse(c);
  const double rho = std::hypot(p.x(), p.y());
  const double cap_side = p.z() >= 0.0 ? 1.0 : -1.0;
  // On the axis every radial direction is equally short; local +x is an
  // arbitrary but reproducible choice.
  const Vec3 radial =
      rho > kTinyLength ? Vec3(p.x() / rho, p.y() / rho, 0.0) : Vec3(Vec3::UnitX());

  // Gaps outside the mantle and beyond the cap: the centre is outside the
  // solid when either is positive, and then the side (radial gap only), the
  // cap face (axial gap only) or the rim circle (both) is closest. The
  // normal is built from the gaps rather than from p minus its clamp, which
  // would cancel to rounding noise for a centre an ulp outside the mantle.
  const double radial_gap = std::max(rho - radius, 0.0);
  const double axial_gap = std::max(std::abs(p.z()) - half_height, 0.0);
  if (radial_gap > 0.0 || axial_gap > 0.0) {
    const double dist = std::hypot(radial_gap, axial_gap);
    const Vec3 n = (radial_gap / dist) * radial + Vec3(0.0, 0.0, cap_side * axial_gap / dist);
    const Vec3 closest(radial_gap > 0.0 ? radius * radial.x() : p.x(),
                       radial_gap > 0.0 ? radius * radial.y() : p.y(),
                       axial_gap > 0.0 ? cap_side * half_height : p.z());
    return emitSphereContact(cyl, p, r, closest, n, r - dist, margin, out);
  }

  // Centre inside (or on the surface): exit through the nearer of the
  // mantle and the cap.
  const double room_side = radius - rho;
  const double room_cap = half_height - std::abs(p.z());
  if (room_cap <= room_side) {
    const Vec3 n(0.0, 0.0, cap_side);
    const Vec3 surface(p.x(), p.y(), cap_side * half_height);
    return emitSphereContact(cyl, p, r, surface, n, r + room_cap, margin, out);
  }
  const Vec3 surface(radius * radial.x(), radius * radial.y(), p.z());
  return emitSphereContact(cyl, p, r, surface, radial, r + room_side, margin, out);
}

int collideCylinderPlane(const Pose& cyl, double radius, double half_height,
                         const PlaneGeom& plane, double margin, ContactPoint out[4]) {
  Vec3 n;
  double offset;
  unitPlane(plane, n, offset);
  const Vec3 axis = cyl.rot * Vec3::UnitZ();
  const double n_along_axis = n.dot(axis);

  // Direction, within the cap planes, pointing "up" the plane normal; the
  // lowest rim point of a cap is cap_centre - radius * up_in_cap.
  Vec3 up_in_cap = n - n_along_axis * axis;
  const double tilt = up_in_cap.norm();
  if (tilt > 1e-9) {
    up_in_cap /= tilt;
  } else {
    // Standing flat: every rim point is equally low; anchor the spread on
    // the body's own x axis so the points rotate with the cylinder.
    up_in_cap = cyl.rot * Vec3::UnitX();
  }
  const Vec3 across = axis.cross(up_in_cap);

  // The lower cap is the one further along -n.
  const double lower_sign = n_along_axis > 0.0 ? -1.0 : 1.0;
  const Vec3 lower_cap = cyl.pos + lower_sign * half_height * axis;
  const Vec3 upper_cap = cyl.pos - lower_sign * half_height * axis;

  // Four points spread on the lower rim give a stable support when standing
  // (and degrade continuously when tilting: the lowest one goes deeper, the
  // opposite one lifts off); the lowest point of the upper rim completes the
  // generatrix of a lying cylinder.
  const Vec3 candidates[5] = {
      lower_cap - radius * up_in_cap, upper_cap - radius * up_in_cap,
      lower_cap + radius * across,    lower_cap - radius * across,
      lower_cap + radius * up_in_cap,
  };

  int count = 0;
  for (const Vec3& x : candidates) {
    ContactPoint c;
    planePointContact(x, n, offset, c);
    if (!withinMargin(c.depth, margin)) continue;
    // Keep the four deepest; insertion keeps the output deepest first and,
    // for equal depths, in candidate order (reproducible).
    int slot = count < 4 ? count : 4;
    while (slot > 0 && out[slot - 1].depth < c.depth) {
      if (slot < 4) out[slot] = out[slot - 1];
      --slot;
    }
    if (slot < 4) {
      out[slot] = c;
      count = std::min(count + 1, 4);
    }
  }
  return count;
}

int collideBoxPlane(const Pose& box, const Vec3& half_extents, const PlaneGeom& plane,
                    double margin, ContactPoint out[8]) {
  Vec3 n;
  double offset;
  unitPlane(plane, n, offset);
  int count = 0;
  for (int corner = 0; corner < 8; ++corner) {
    const Vec3 local((corner & 1) ? half_extents.x() : -half_extents.x(),
                     (corner & 2) ? half_extents.y() : -half_extents.y(),
                     (corner & 4) ? half_extents.z() : -half_extents.z());
    ContactPoint c;
    planePointContact(box.apply(local), n, offset, c);
    if (withinMargin(c.depth, margin)) out[count++] = c;
  }
  return count;
}

}  // namespace berm_sim
