// The CAT 797F haul truck (model.md section 4) built on the physics core from
// its URDF (links, masses, joints, meshes) and its extension file
// config/truck.yaml (tyre compliance, suspension springs, the loop-closing
// rear strut, drivetrain shafts and couplings, load states).
//
// Mapping (URDF -> core):
//   link                      -> rigid body at its centre of mass (link axes);
//                                shaft links (yaml `shafts`) -> 1-DoF shaft bodies
//   fixed joint               -> Lock, or CompliantLock if listed in
//                                `compliant_joints` (the two-body tyre)
//   continuous/revolute joint -> Hinge about the URDF axis (limits if revolute);
//                                a joint onto a shaft link adds no constraint:
//                                the shaft's only DoF is its rotation
//   prismatic joint           -> Prismatic along the axis, plus a Lock1D
//                                spring-damper if listed in `springs`
//   yaml `loop_joints`        -> the same, closing loops a URDF tree cannot hold
//   yaml `couplings`          -> one VelocityCoupling row on joint velocities
//   <collision> cylinder      -> Cylinder shape (tyres); mesh -> TriMesh shape
//                                (chassis, dump body: particle contact); box ->
//                                Box shape. Truck shapes never collide with
//                                each other.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "berm_sim/assets/robot_model.h"
#include "berm_sim/assets/truck_config.h"
#include "berm_sim/core/world.h"

namespace berm_sim {

struct TruckOptions {
  std::string load_state = "loaded";  // a key of the yaml's load_states
  /// The chassis link frame in the world at the URDF zero configuration
  /// (tyres undeflected, touching z = 0 for the identity).
  Pose placement;
  /// Initial forward speed along the chassis x axis [m/s]; the wheels spin
  /// at the matching rolling speed and the drivetrain shafts follow.
  double speed = 0.0;
  /// Drivetrain: gear engaged (-1: the yaml's `gear_box.engaged`, 0:
  /// neutral, 1: engaged), total brake torque over the six wheels [N m]
  /// (negative: the yaml's drivetrain.brake_torque) and the drive torque on
  /// the engine shaft [N m] (NaN: the yaml's drivetrain.drive_torque).
  int gear_engaged = -1;
  double brake_torque = -1.0;
  double drive_torque = std::numeric_limits<double>::quiet_NaN();
  /// The link the drive torque acts on.
  std::string engine_shaft = "engine_shaft";
  /// Material ids of the truck's tyres and of its chassis/body meshes.
  std::uint16_t tyre_material = 0;
  std::uint16_t steel_material = 0;
  /// Collision group of the truck's shapes (they ignore each other).
  std::uint32_t collision_group = 1u << 1;
};

/// The largest drive torque on the engine shaft [N m], either way: 10x the
/// model's 20 kN m test drive (0.59 m/s^2 loaded through gear 2 and the
/// final drive 19.5, config/truck.yaml), so about 0.6 g loaded; the real
/// engine's peak is near 16 kN m. Beyond it a command is refused: 1e10 N m
/// blew the run up.
constexpr double kMaxDriveTorque = 2e5;
/// The largest total brake torque over the six wheels [N m]: about twice
/// what locks the loaded truck's wheels on the terrain (0.8 x 629 t x g x
/// 2 m = 9.9e6 N m).
constexpr double kMaxBrakeTorque = 2e7;

/// Empty if the torques are in range (finite, |drive| <= kMaxDriveTorque,
/// 0 <= brake <= kMaxBrakeTorque), else what is wrong, naming the torque and
/// its value: "drive torque 1e+10 N m is outside [-200000, 200000] N m".
std::string truckTorqueError(double drive_torque, double brake_torque);
/// Throws std::invalid_argument(truckTorqueError(...)) when it is not empty:
/// the check of every torque set on a Truck (build, applyDriveTorque,
/// setBrakeTorque), shared by the command line and the node's ~truck_cmd.
void checkTruckTorques(double drive_torque, double brake_torque);

/// One converted constraint, by its Table 3 role.
enum class TruckConstraintRole { BodyLock, Suspension, WheelAxle, TyreHub, Coupling, Other };

class Truck {
 public:
  /// Adds the truck's bodies, shapes and joints to `world`. Throws AssetError
  /// (naming the yaml or URDF file) for inconsistent descriptions.
  static Truck build(World& world, const RobotModel& model, const TruckConfig& config,
                     const TruckOptions& options = TruckOptions());

  /// World body of a URDF link (throws std::out_of_range naming it).
  std::uint32_t body(const std::string& link) const;
  /// World joint of a URDF/loop joint or coupling (throws std::out_of_range).
  std::uint32_t joint(const std::string& name) const;
  bool hasJoint(const std::string& name) const;

  std::uint32_t chassis() const { return chassis_; }
  /// The truck's bodies, each once, in link order (a frame link has none).
  const std::vector<std::uint32_t>& bodies() const { return bodies_; }
  /// Every URDF link, depth-first (RobotModel::links), frame links included.
  const std::vector<std::string>& links() const { return links_; }
  /// The link whose body `body` is (its first link); throws std::out_of_range.
  const std::string& linkOfBody(std::uint32_t body) const;
  /// Tyre bodies of the front and the rear axle (by x position relative to
  /// the mid-wheelbase).
  const std::vector<std::uint32_t>& frontTyres() const { return front_tyres_; }
  const std::vector<std::uint32_t>& rearTyres() const { return rear_tyres_; }

  double totalMass() const { return total_mass_; }
  /// Degrees of freedom before constraints (6 per body, 1 per shaft; model.md
  /// Table 2: 105) and removed by the constraints counted as in Table 3.
  int coordinates() const { return coordinates_; }
  int removedDof() const;
  /// Counts of constraints per Table 3 role.
  int constraintCount(TruckConstraintRole role) const;
  /// The URDF joint names (and loop joints, couplings) by world joint index.
  const std::vector<std::pair<std::string, std::uint32_t>>& jointNames() const { return joint_names_; }

  /// The frame of URDF link `i` (index into links()) in the world: the body
  /// pose moved from the centre of mass back to the link origin; a shaft
  /// link (a 1-DoF shaft body) keeps its zero-configuration pose relative to
  /// its parent link; a frame link (massless, no collision, a fixed leaf:
  /// base_link) has no body and moves with its parent's.
  Pose linkPose(const World& w, std::size_t i) const;

  /// Forward speed of the chassis centre of mass along its x axis [m/s].
  double forwardSpeed(const World& w) const;
  /// Sets every body to the forward speed `speed` along the chassis x axis
  /// (rigid translation), the wheels to the rolling speed v / R and the
  /// shafts to the speeds the engaged couplings impose.
  void setSpeed(World& w, double speed) const;
  /// Applies this step's drive torque [N m] to the engine shaft about its
  /// axis, with the reaction on the chassis (the engine block). Call before
  /// every World::step() (forces are cleared after each step). It moves the
  /// truck only with the gear box engaged. Throws std::invalid_argument
  /// outside [-kMaxDriveTorque, kMaxDriveTorque] (checkTruckTorques).
  void applyDriveTorque(World& w, double torque) const;
  /// The drive torque of the options or the yaml (drivetrain.drive_torque).
  double driveTorque() const { return drive_torque_; }
  /// Total brake torque over the six wheels [N m] (0: free rolling).
  double brakeTorque() const { return brake_torque_; }
  /// Sets the total brake torque (0 to kMaxBrakeTorque, else
  /// std::invalid_argument and nothing changes) over the six wheels from the
  /// next step on: each wheel hinge's motor holds zero speed up to a sixth of it.
  void setBrakeTorque(World& w, double total);
  bool gearEngaged() const { return gear_engaged_; }
  /// True if the truck has a gear box coupling (config couplings.gear_box).
  bool hasGearBox() const;
  /// Engages the gear box (true: a rigid gear, as couplings.gear_box's ratio)
  /// or puts it in neutral (false) from the next step on. Engaging first sets
  /// the main and engine shafts to the speeds the engaged couplings impose on
  /// the wheels' (a driver matching the engine speed): no impulse on the
  /// wheels. Throws std::logic_error without a gear box.
  void setGearEngaged(World& w, bool engaged);

 private:
  /// The steps of build() (truck.cpp).
  struct Builder;

  /// Sets each shaft that an engaged coupling ties to known speeds (the
  /// wheels, then shaft by shaft) to the speed the coupling imposes.
  void matchShaftSpeeds(World& w) const;

  std::vector<std::string> links_;
  std::vector<std::uint32_t> link_body_;  // per link: its body (a frame link: its parent's)
  std::vector<std::uint32_t> bodies_;     // the truck's bodies, each once, in link order
  std::vector<std::pair<std::string, std::uint32_t>> joint_names_;
  std::vector<std::pair<TruckConstraintRole, int>> roles_;  // per joint: role, DoF removed (Table 3)
  std::vector<std::uint32_t> front_tyres_, rear_tyres_;
  struct Wheel {
    std::uint32_t joint, hub, tyre;
    double radius;
  };
  std::vector<Wheel> wheels_;
  std::vector<int> shaft_links_;
  std::vector<Pose> body_to_link_;    // per link: the link frame in its body's frame
  std::vector<int> link_parent_;      // per link: the parent link (-1 for the root)
  std::vector<Pose> rel_to_parent_;   // per link: the link frame in its parent's, zero configuration
  std::vector<char> link_is_shaft_;
  std::uint32_t chassis_ = 0;
  int engine_shaft_ = -1;  // body of the shaft the drive torque acts on
  double drive_torque_ = 0.0, brake_torque_ = 0.0;
  bool gear_engaged_ = false;
  double total_mass_ = 0.0;
  int coordinates_ = 0;
};

/// Sum of the tyre-terrain normal contact forces of the last step [N] on the
/// given tyre bodies (contacts with the static world body).
double tyreGroundForce(const World& w, const std::vector<std::uint32_t>& tyres);

}  // namespace berm_sim
