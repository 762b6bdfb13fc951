// The narrow phase by pair of primitive types: one table instead of a switch
// per caller. A particle is a sphere here, so particle-shape and shape-shape
// contacts go through the same entries.
#pragma once

#include "berm_sim/core/body.h"
#include "berm_sim/core/collide.h"

namespace berm_sim {

/// The most contact points one pair gives (a box on a plane: its 8 vertices).
constexpr int kMaxPairContacts = 8;

/// The size of a pair's contacts: the arm of the rolling resistance and the
/// effective diameter of the Hertz law (model.md section 1).
struct ContactSize {
  double rolling_radius = 0.0;  // [m]
  double eff_diameter = 1.0;    // [m]
};

/// One ordered pair of primitive types (A, B): its contacts in collide.h's
/// conventions (normal from B to A; at most kMaxPairContacts into `out`),
/// with A at pose pa and B at pb in the world.
struct ShapePairCollider {
  int (*collide)(const Shape& a, const Pose& pa, const Shape& b, const Pose& pb, double margin,
                 ContactPoint* out) = nullptr;
  ContactSize (*size)(const Shape& a, const Shape& b) = nullptr;
  explicit operator bool() const { return collide != nullptr; }
};

/// The entry for (a, b); empty where the pair is generated the other way
/// round (take (b, a) and swap) or not at all (box-box, cylinder-box,
/// mesh-mesh, anything on a mesh but a sphere, ...).
const ShapePairCollider& shapePairCollider(ShapeType a, ShapeType b);

/// Plane shape s at `pose`, in world coordinates.
PlaneGeom worldPlane(const Shape& s, const Pose& pose);

}  // namespace berm_sim
