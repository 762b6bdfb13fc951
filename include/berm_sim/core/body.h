// Rigid bodies (the multibody part: truck links, walls, terrain) and the
// shapes attached to them.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "berm_sim/core/collide.h"
#include "berm_sim/core/math.h"

namespace berm_sim {

class TriMesh;

enum class MotionType : std::uint8_t {
  Static,     // never moves, infinite mass
  Kinematic,  // moves with a prescribed velocity, infinite mass
  Dynamic,    // integrated from forces and constraint impulses
};

enum class ShapeType : std::uint8_t { Sphere, Plane, Box, Cylinder, Mesh };

/// A collision shape fixed to a body. Geometry is given in the shape's local
/// frame, which sits at `local` in the body frame.
struct Shape {
  ShapeType type = ShapeType::Sphere;
  std::uint32_t body = 0;
  Pose local;                 // shape frame in the body frame
  double radius = 0.0;        // sphere, cylinder [m]
  double half_height = 0.0;   // cylinder, along local z [m]
  Vec3 half_extents = Vec3::Zero();  // box [m]
  PlaneGeom plane;            // plane in the shape frame
  std::shared_ptr<const TriMesh> mesh;
  std::uint16_t material = 0;
  /// Shapes collide only when (a.group & b.mask) && (b.group & a.mask).
  std::uint32_t group = 1, mask = 0xffffffffu;
};

struct Body {
  std::string name;
  MotionType motion = MotionType::Dynamic;
  double mass = 1.0;                        // [kg]
  Mat3 inertia = Mat3::Identity();          // about the centre of mass, body frame [kg m^2]
  Pose pose;                                // centre-of-mass frame in the world
  Vec3 v = Vec3::Zero();                    // linear velocity of the centre of mass [m/s]
  Vec3 w = Vec3::Zero();                    // angular velocity, world frame [rad/s]
  Vec3 force = Vec3::Zero();                // applied this step, world [N]; cleared after step
  Vec3 torque = Vec3::Zero();               // applied this step, world [N m]; cleared after step
  bool gravity = true;
  /// A shaft has one rotational DoF about `shaft_axis` (body frame): its
  /// inverse mass matrix is (1/J) a a^T with J = a^T I a; it does not
  /// translate. Used for drivetrain shafts (model.md Table 2).
  bool shaft = false;
  Vec3 shaft_axis = Vec3::UnitX();
  std::vector<std::uint32_t> shapes;        // indices into World::shapes()

  bool dynamic() const { return motion == MotionType::Dynamic; }
  double invMass() const { return dynamic() && !shaft ? 1.0 / mass : 0.0; }
  /// World-frame inverse inertia tensor (zero unless dynamic).
  Mat3 invInertiaWorld() const;
  /// Velocity of a world point attached to the body.
  Vec3 pointVelocity(const Vec3& p) const { return v + w.cross(p - pose.pos); }
};

/// World-space bounding box of a shape placed at `pose` (conservative for
/// meshes: the box around the local bounding box's corners).
Aabb shapeBounds(const Shape& s, const Pose& pose);

/// Mass properties of solid primitives of uniform density.
Mat3 sphereInertia(double mass, double radius);
Mat3 boxInertia(double mass, const Vec3& half_extents);
/// Solid cylinder with its axis along local z.
Mat3 cylinderInertia(double mass, double radius, double half_height);

/// Checks that an inertia tensor is symmetric positive definite and satisfies
/// the triangle inequality of principal moments. Returns an empty string when
/// valid, else a description of the problem.
std::string checkInertia(const Mat3& inertia);

}  // namespace berm_sim
