// Building the truck on the physics core (truck.h).
#include "berm_sim/study/truck.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <stdexcept>
#include <utility>

#include "berm_sim/assets/asset_error.h"
#include "berm_sim/assets/mesh_loader.h"
#include "berm_sim/core/trimesh.h"

namespace berm_sim {
namespace {

Pose translation(const Vec3& p) {
  Pose t;
  t.pos = p;
  return t;
}

/// A rotation taking z onto `axis` (joint frames: hinges turn about z,
/// prismatic joints and springs act along z).
Quat zOnto(const Vec3& axis) { return Quat::FromTwoVectors(Vec3::UnitZ(), axis.normalized()); }

/// Frames of a hinge or prismatic joint (both act about / along frame z):
/// the URDF joint frame turned so z is the joint axis, in each body's
/// centre-of-mass frame; the URDF limits (a continuous joint has none).
void setAxisFrames(Joint& j, const Pose& frame_world, const UrdfJoint& u, const Pose& com_a, const Pose& com_b) {
  Pose f = frame_world;
  f.rot = (frame_world.rot * zOnto(u.axis)).normalized();
  j.frame_a = com_a.inverse() * f;
  j.frame_b = com_b.inverse() * f;
  if (u.has_limits && u.type != UrdfJointType::Continuous) {
    j.limit.enabled = true;
    j.limit.lower = u.lower;
    j.limit.upper = u.upper;
  }
}

/// Inertia of a rigid payload added to a link (truck.yaml load_states):
/// parallel-axis shifts of both parts to the combined centre of mass.
void addPayload(double& mass, Vec3& com, Mat3& inertia, const TruckLoadState& s) {
  auto shift = [](const Vec3& d) { return Mat3(d.squaredNorm() * Mat3::Identity() - d * d.transpose()); };
  const double m = mass, m2 = mass + s.extra_mass;
  const Vec3 c = com, c2 = com + s.com_shift;
  const Vec3 p = c + s.com_shift * (m2 / s.extra_mass);  // payload's own centre
  Mat3 own = Mat3::Zero();
  own.diagonal() = s.extra_inertia;
  inertia = inertia + m * shift(c - c2) + own + s.extra_mass * shift(p - c2);
  mass = m2;
  com = c2;
}

struct JointInfo {
  std::string name;
  UrdfJoint urdf;
  int parent = -1, child = -1;  // link indices
};

/// A massless frame link: no <inertial>, no <collision>, a leaf joined to
/// its parent by a fixed joint (REP 105's base_link).
bool isFrameLink(const RobotModel& model, const UrdfLink& l) {
  if (l.has_inertial || !l.collisions.empty() || !l.child_joints.empty() || l.parent_joint.empty()) return false;
  return model.joint(l.parent_joint).type == UrdfJointType::Fixed;
}

}  // namespace

std::string truckTorqueError(double drive, double brake) {
  char buf[160];
  if (!(std::isfinite(drive) && std::fabs(drive) <= kMaxDriveTorque)) {
    std::snprintf(buf, sizeof buf, "drive torque %g N m is outside [%g, %g] N m (on the engine shaft)", drive,
                  -kMaxDriveTorque, kMaxDriveTorque);
    return buf;
  }
  if (!(std::isfinite(brake) && brake >= 0.0 && brake <= kMaxBrakeTorque)) {
    std::snprintf(buf, sizeof buf, "brake torque %g N m is outside [0, %g] N m (over the six wheels)", brake,
                  kMaxBrakeTorque);
    return buf;
  }
  return "";
}

void checkTruckTorques(double drive, double brake) {
  const std::string e = truckTorqueError(drive, brake);
  if (!e.empty()) throw std::invalid_argument(e);
}

// Truck::build as a recipe: each step below adds one kind of thing to the
// world, in the order the world ids (bodies, shapes, joints) have always
// been handed out, so a built truck is the same bit for bit.
struct Truck::Builder {
  World& world;
  const RobotModel& model;
  const TruckConfig& config;
  const TruckOptions& opt;
  Truck t;
  const TruckLoadState* load = nullptr;
  std::size_t nl = 0;                  // links
  std::vector<Pose> link_pose;         // link frames, zero configuration
  std::vector<Pose> com_pose;          // link centres of mass (the bodies' frames)
  std::vector<int> is_shaft;           // per link: a drivetrain shaft (truck.yaml shafts)
  std::vector<int> is_frame;           // per link: a massless frame link (base_link), no body
  std::vector<double> tyre_radius;     // per link: its largest cylinder (0: none)
  std::vector<JointInfo> joints;       // the URDF tree's joints, then the loop joints
  std::map<std::string, const JointInfo*> by_name;

  Builder(World& w, const RobotModel& m, const TruckConfig& c, const TruckOptions& o)
      : world(w), model(m), config(c), opt(o), nl(m.links.size()) {}

  void checkInputs();
  void placeLinks();
  void addBodies();
  void recordLinkTree();
  void addShapes();
  void listJoints();
  void addJoints();
  void sortTyresByAxle();
  void addCouplings();
  void setDrivetrain();

  std::uint32_t addJoint(const Joint& j, const std::string& name, TruckConstraintRole role, int removed);
  int subtreeTyre(int link) const;
  Shape collisionShape(const UrdfGeometry& g, std::size_t link, const Pose& to_body,
                       std::map<std::string, std::shared_ptr<const TriMesh>>& meshes);
  void addFixedJoint(const JointInfo& ji, Joint& j, const Pose& frame_world);
  void addHingeJoint(const JointInfo& ji, Joint& j, const Pose& frame_world);
  void addPrismaticJoint(const JointInfo& ji, Joint& j, const Pose& frame_world);
  void addCoupling(const TruckCoupling& cp);
};

Truck Truck::build(World& world, const RobotModel& model, const TruckConfig& config, const TruckOptions& opt) {
  Builder b(world, model, config, opt);
  b.checkInputs();
  b.placeLinks();
  b.addBodies();
  b.recordLinkTree();
  b.addShapes();
  b.listJoints();
  b.addJoints();
  b.sortTyresByAxle();
  b.addCouplings();
  b.setDrivetrain();
  for (std::size_t i = 0; i < b.nl; ++i)
    if (!b.is_frame[i]) b.t.bodies_.push_back(b.t.link_body_[i]);
  b.t.setSpeed(world, opt.speed);
  return std::move(b.t);
}

/// The yaml against the URDF, both torques, and the load state.
void Truck::Builder::checkInputs() {
  checkTruckConfig(config, model);
  {
    // The yaml's torques are named by their keys; the options' are arguments.
    const std::string e = truckTorqueError(config.drive_torque, config.brake_torque);
    if (!e.empty()) throw AssetError(config.file, "drivetrain", e);
    checkTruckTorques(std::isnan(opt.drive_torque) ? 0.0 : opt.drive_torque, std::max(0.0, opt.brake_torque));
  }
  load = config.findLoadState(opt.load_state);
  if (!load) {
    std::string known;
    for (const auto& s : config.load_states) known += (known.empty() ? "" : ", ") + s.name;
    throw AssetError(config.file, "load_states", "no load state '" + opt.load_state + "' (known: " + known + ")");
  }
}

/// Link frames at the zero configuration: links are depth-first from the
/// root and joints[i] is the parent joint of links[i + 1].
void Truck::Builder::placeLinks() {
  link_pose.resize(nl);
  link_pose[0] = opt.placement;
  for (std::size_t i = 0; i < model.joints.size(); ++i) {
    const UrdfJoint& j = model.joints[i];
    link_pose[model.linkIndex(j.child)] = link_pose[model.linkIndex(j.parent)] * j.origin;
  }
}

/// One body per link: a shaft (a single rotation, unit mass, the yaml's
/// inertia, no gravity) or the link's inertial, with the load state's payload
/// on its link.
void Truck::Builder::addBodies() {
  com_pose.resize(nl);
  is_shaft.assign(nl, 0);
  is_frame.assign(nl, 0);
  t.links_.resize(nl);
  t.link_body_.resize(nl);
  for (std::size_t i = 0; i < nl; ++i) {
    const UrdfLink& l = model.links[i];
    t.links_[i] = l.name;
    if (isFrameLink(model, l)) {
      // A massless frame link (base_link): no body of its own, it rides on
      // its parent's body (no body, shape or joint is added for it).
      const std::size_t parent = static_cast<std::size_t>(model.linkIndex(model.joint(l.parent_joint).parent));
      is_frame[i] = 1;
      com_pose[i] = com_pose[parent];
      t.link_body_[i] = t.link_body_[parent];
      continue;
    }
    if (!l.has_inertial) {
      throw AssetError(model.source, "link '" + l.name + "'", "a truck link needs an <inertial>");
    }
    Body b;
    b.name = l.name;
    double mass = l.mass;
    Vec3 com = l.com.pos;
    Mat3 inertia = l.inertia;
    if (load->link == l.name && load->extra_mass > 0.0) addPayload(mass, com, inertia, *load);
    com_pose[i] = link_pose[i] * translation(com);
    b.pose = com_pose[i];
    const double shaft_j = config.shaftInertia(l.name);
    if (shaft_j > 0.0) {
      const UrdfJoint& pj = model.joint(l.parent_joint);
      b.shaft = true;
      b.shaft_axis = pj.axis.normalized();
      b.mass = 1.0;
      b.inertia = shaft_j * Mat3::Identity();
      b.gravity = false;
      is_shaft[i] = 1;
      t.coordinates_ += 1;
    } else {
      b.mass = mass;
      b.inertia = inertia;
      const std::string bad = checkInertia(inertia);
      if (!bad.empty()) throw AssetError(model.source, "link '" + l.name + "' <inertial>", bad);
      t.total_mass_ += mass;
      t.coordinates_ += 6;
    }
    t.link_body_[i] = world.addBody(b);
  }
  t.chassis_ = t.link_body_[0];
}

/// What the truck keeps of the link tree to place its links later: each
/// link in its body's frame and in its parent link's.
void Truck::Builder::recordLinkTree() {
  t.body_to_link_.resize(nl);
  t.link_parent_.assign(nl, -1);
  t.rel_to_parent_.resize(nl);
  t.link_is_shaft_.assign(nl, 0);
  for (std::size_t i = 0; i < nl; ++i) {
    t.body_to_link_[i] = com_pose[i].inverse() * link_pose[i];
    t.link_is_shaft_[i] = static_cast<char>(is_shaft[i]);
    const UrdfLink& l = model.links[i];
    if (l.parent_joint.empty()) continue;
    const int parent = static_cast<int>(model.linkIndex(model.joint(l.parent_joint).parent));
    t.link_parent_[i] = parent;
    t.rel_to_parent_[i] = link_pose[static_cast<std::size_t>(parent)].inverse() * link_pose[i];
  }
}

/// The links' collision geometry (shafts have none); each mesh file (and
/// scale) is loaded once and shared.
void Truck::Builder::addShapes() {
  std::map<std::string, std::shared_ptr<const TriMesh>> meshes;
  tyre_radius.assign(nl, 0.0);
  for (std::size_t i = 0; i < nl; ++i) {
    const UrdfLink& l = model.links[i];
    if (is_shaft[i]) continue;
    const Pose to_body = translation(-(com_pose[i].rot.conjugate() * (com_pose[i].pos - link_pose[i].pos)));
    for (const UrdfGeometry& g : l.collisions) world.addShape(t.link_body_[i], collisionShape(g, i, to_body, meshes));
  }
}

/// One URDF collision element as a shape in its body's frame: cylinders are
/// tyres (the tyre material; the link's tyre radius), the rest steel.
Shape Truck::Builder::collisionShape(const UrdfGeometry& g, std::size_t link, const Pose& to_body,
                                     std::map<std::string, std::shared_ptr<const TriMesh>>& meshes) {
  Shape s;
  s.local = to_body * g.origin;
  s.material = opt.steel_material;
  s.group = opt.collision_group;
  s.mask = ~opt.collision_group;
  switch (g.kind) {
    case UrdfGeometryKind::Cylinder:
      s.type = ShapeType::Cylinder;
      s.radius = g.radius;
      s.half_height = 0.5 * g.length;
      s.material = opt.tyre_material;
      tyre_radius[link] = std::max(tyre_radius[link], g.radius);
      break;
    case UrdfGeometryKind::Box:
      s.type = ShapeType::Box;
      s.half_extents = 0.5 * g.size;
      break;
    case UrdfGeometryKind::Sphere:
      s.type = ShapeType::Sphere;
      s.radius = g.radius;
      break;
    case UrdfGeometryKind::Mesh: {
      s.type = ShapeType::Mesh;
      const std::string key = g.mesh_file + "|" + std::to_string(g.mesh_scale.x()) + "," +
                              std::to_string(g.mesh_scale.y()) + "," + std::to_string(g.mesh_scale.z());
      auto it = meshes.find(key);
      if (it == meshes.end()) {
        it = meshes.emplace(key, std::make_shared<const TriMesh>(loadTriMesh(g.mesh_file, g.mesh_scale))).first;
      }
      s.mesh = it->second;
      break;
    }
  }
  return s;
}

/// The URDF tree's joints, then the loop joints, each with its link indices.
void Truck::Builder::listJoints() {
  for (const UrdfJoint& j : model.joints) {
    joints.push_back({j.name, j, model.linkIndex(j.parent), model.linkIndex(j.child)});
  }
  for (const UrdfJoint& j : config.loop_joints) {
    joints.push_back({j.name, j, model.linkIndex(j.parent), model.linkIndex(j.child)});
  }
  for (const JointInfo& ji : joints) by_name[ji.name] = &ji;
}

std::uint32_t Truck::Builder::addJoint(const Joint& j, const std::string& name, TruckConstraintRole role, int removed) {
  const std::uint32_t id = world.addJoint(j);
  t.joint_names_.emplace_back(name, id);
  t.roles_.emplace_back(role, removed);
  return id;
}

/// Wheels: hinges whose child chain of fixed joints carries a cylinder; the
/// tyre is the link with the largest cylinder in that chain (the hub has a
/// smaller one of its own). -1 if there is none.
int Truck::Builder::subtreeTyre(int link) const {
  int best = -1;
  for (int k = link; k >= 0;) {
    if (tyre_radius[k] > 0.0 && (best < 0 || tyre_radius[k] > tyre_radius[best])) best = k;
    int next = -1;
    for (const std::string& cj : model.links[k].child_joints) {
      const UrdfJoint& c = model.joint(cj);
      if (c.type == UrdfJointType::Fixed) next = model.linkIndex(c.child);
    }
    k = next;
  }
  return best;
}

/// Every joint but those of a shaft (a shaft's rotation is its only DoF),
/// by its URDF type.
void Truck::Builder::addJoints() {
  for (const JointInfo& ji : joints) {
    const UrdfJoint& u = ji.urdf;
    const int p = ji.parent, c = ji.child;
    if (is_shaft[c]) continue;
    if (is_frame[c]) continue;  // a frame link has no body to join
    const Pose frame_world = link_pose[p] * u.origin;
    Joint j;
    j.name = ji.name;
    j.body_a = t.link_body_[p];
    j.body_b = t.link_body_[c];
    switch (u.type) {
      case UrdfJointType::Fixed:
        addFixedJoint(ji, j, frame_world);
        break;
      case UrdfJointType::Continuous:
      case UrdfJointType::Revolute:
        addHingeJoint(ji, j, frame_world);
        break;
      case UrdfJointType::Prismatic:
        addPrismaticJoint(ji, j, frame_world);
        break;
      case UrdfJointType::Floating:
      case UrdfJointType::Planar:
        throw AssetError(model.source, "joint '" + ji.name + "'",
                         std::string("joint type '") + toString(u.type) + "' is not supported for the truck (" +
                             model.links[p].name + " -> " + model.links[c].name + ")");
    }
  }
}

/// A fixed joint: a compliant lock where truck.yaml gives it stiffness (the
/// tyre mounts), else a rigid lock.
void Truck::Builder::addFixedJoint(const JointInfo& ji, Joint& j, const Pose& frame_world) {
  j.frame_a = com_pose[ji.parent].inverse() * frame_world;
  j.frame_b = com_pose[ji.child].inverse() * frame_world;
  if (const TruckCompliantJoint* cj = config.findCompliant(ji.name)) {
    j.type = JointType::CompliantLock;
    for (int k = 0; k < 6; ++k) j.elasticity[k] = Elasticity{cj->stiffness[k], cj->damping[k]};
    addJoint(j, ji.name, TruckConstraintRole::TyreHub, 6);
  } else {
    j.type = JointType::Lock;
    addJoint(j, ji.name, TruckConstraintRole::BodyLock, 6);
  }
}

/// A hinge; a wheel axle (a tyre in its fixed chain) also gets the brake
/// and becomes one of the truck's wheels.
void Truck::Builder::addHingeJoint(const JointInfo& ji, Joint& j, const Pose& frame_world) {
  const int c = ji.child;
  setAxisFrames(j, frame_world, ji.urdf, com_pose[ji.parent], com_pose[c]);
  j.type = JointType::Hinge;
  const int tyre = subtreeTyre(c);
  const double brake = opt.brake_torque >= 0.0 ? opt.brake_torque : config.brake_torque;
  // A brake is a hinge motor holding zero speed up to its torque.
  if (tyre >= 0 && brake > 0.0) {
    j.motor.enabled = true;
    j.motor.target_speed = 0.0;
    j.motor.max_force = brake / 6.0;  // shared by the six wheels
  }
  const std::uint32_t id = addJoint(j, ji.name, TruckConstraintRole::WheelAxle, 5);
  if (tyre >= 0) {
    t.wheels_.push_back({id, t.link_body_[c], t.link_body_[tyre], tyre_radius[tyre]});
  }
}

/// A prismatic joint; a suspension strut (truck.yaml springs) also gets its
/// spring as a 1D lock along the axis.
void Truck::Builder::addPrismaticJoint(const JointInfo& ji, Joint& j, const Pose& frame_world) {
  setAxisFrames(j, frame_world, ji.urdf, com_pose[ji.parent], com_pose[ji.child]);
  j.type = JointType::Prismatic;
  const TruckSpring* sp = config.findSpring(ji.name);
  // Table 3 counts prismatic + lock 1D as 4 + 1 DoF removed.
  addJoint(j, ji.name, sp ? TruckConstraintRole::Suspension : TruckConstraintRole::Other, sp ? 4 : 5);
  if (sp) {
    Joint s = j;
    s.name = ji.name + "/spring";
    s.type = JointType::Lock1D;
    s.limit = JointLimit{};
    s.spring = Elasticity{sp->stiffness, sp->damping};
    // Force on the child along +axis: -k (d - rest) = -(preload + k d).
    s.rest_length = -sp->preload / sp->stiffness;
    addJoint(s, s.name, TruckConstraintRole::Suspension, 1);
  }
}

/// Tyres by axle: front of the mean tyre position along the chassis x.
void Truck::Builder::sortTyresByAxle() {
  std::vector<std::pair<double, std::uint32_t>> tyres;
  for (const Wheel& wh : t.wheels_) {
    const int li = static_cast<int>(std::find(t.link_body_.begin(), t.link_body_.end(), wh.tyre) - t.link_body_.begin());
    tyres.emplace_back(link_pose[0].applyInverse(com_pose[li].pos).x(), wh.tyre);
  }
  double mean_x = 0.0;
  for (const auto& ty : tyres) mean_x += ty.first / tyres.size();
  for (const auto& ty : tyres) (ty.first > mean_x ? t.front_tyres_ : t.rear_tyres_).push_back(ty.second);
}

void Truck::Builder::addCouplings() {
  for (const TruckCoupling& cp : config.couplings) addCoupling(cp);
}

/// A drivetrain coupling as a velocity coupling: sum_i ratio_i qdot_i with
/// qdot of joint (P -> C) about axis a = (w_C - w_P) . a; terms on the same
/// body merge into one axis. Engaged (rigid) or not as the yaml says, the
/// gear box as the options say when they do.
void Truck::Builder::addCoupling(const TruckCoupling& cp) {
  std::vector<std::pair<std::uint32_t, Vec3>> acc;  // body, world axis * coefficient
  auto accumulate = [&](std::uint32_t body, const Vec3& v) {
    for (auto& a : acc) {
      if (a.first == body) {
        a.second += v;
        return;
      }
    }
    acc.emplace_back(body, v);
  };
  for (const TruckCouplingTerm& term : cp.terms) {
    const JointInfo& ji = *by_name.at(term.joint);
    const Vec3 axis_world = (link_pose[ji.parent] * ji.urdf.origin).rot * ji.urdf.axis.normalized();
    accumulate(t.link_body_[ji.child], term.ratio * axis_world);
    accumulate(t.link_body_[ji.parent], -term.ratio * axis_world);
  }
  Joint j;
  j.name = cp.name;
  j.type = JointType::VelocityCoupling;
  for (const auto& a : acc) {
    const double n = a.second.norm();
    if (n < 1e-12) continue;  // cancelled (e.g. both shafts turn in the chassis)
    const Body& b = world.body(a.first);
    j.terms.push_back({a.first, b.pose.rot.conjugate() * (a.second / n), n});
  }
  if (j.terms.size() < 2 || j.terms.size() > static_cast<std::size_t>(kMaxCouplingTerms)) {
    throw AssetError(config.file, "couplings." + cp.name,
                     "the coupling acts on " + std::to_string(j.terms.size()) + " bodies (2 to " +
                         std::to_string(kMaxCouplingTerms) + " supported)");
  }
  j.body_a = j.terms[0].body;
  j.body_b = j.terms[1].body;
  const bool engaged_override = opt.gear_engaged >= 0;
  const bool engaged = engaged_override && cp.name == "gear_box" ? opt.gear_engaged == 1 : cp.engaged;
  j.max_torque = engaged ? kInfinity : 0.0;
  addJoint(j, cp.name, TruckConstraintRole::Coupling, 1);
}

/// The brake and drive torques (options over the yaml), the engine shaft
/// and the gear box's state as built.
void Truck::Builder::setDrivetrain() {
  t.shaft_links_ = is_shaft;
  t.brake_torque_ = opt.brake_torque >= 0.0 ? opt.brake_torque : config.brake_torque;
  t.drive_torque_ = std::isnan(opt.drive_torque) ? config.drive_torque : opt.drive_torque;
  const int engine = model.linkIndex(opt.engine_shaft);
  if (engine >= 0 && is_shaft[engine]) t.engine_shaft_ = static_cast<int>(t.link_body_[engine]);
  if (t.drive_torque_ != 0.0 && t.engine_shaft_ < 0) {
    throw AssetError(config.file, "drivetrain.drive_torque",
                     "a drive torque needs the shaft link '" + opt.engine_shaft + "' (listed under shafts)");
  }
  for (const auto& jn : t.joint_names_) {
    if (jn.first == "gear_box") t.gear_engaged_ = world.joints()[jn.second].max_torque != 0.0;
  }
}

const std::string& Truck::linkOfBody(std::uint32_t body) const {
  for (std::size_t i = 0; i < links_.size(); ++i)
    if (link_body_[i] == body) return links_[i];
  throw std::out_of_range("truck has no body " + std::to_string(body));
}

void Truck::setSpeed(World& world, double speed) const {
  const Body& chassis = world.body(chassis_);
  const Vec3 forward = chassis.pose.rot * Vec3::UnitX();
  for (std::size_t i = 0; i < link_body_.size(); ++i) {
    Body& b = world.body(link_body_[i]);
    b.v = shaft_links_[i] ? Vec3::Zero() : Vec3(speed * forward);
    b.w = Vec3::Zero();
  }
  // Rolling without slip: w = v / R about the axle for hub and tyre.
  for (const Wheel& wh : wheels_) {
    const Joint& j = world.joints()[wh.joint];
    const Body& parent = world.body(j.body_a);
    const Vec3 axle = parent.pose.rot * (j.frame_a.rot * Vec3::UnitZ());
    world.body(wh.hub).w = (speed / wh.radius) * axle;
    world.body(wh.tyre).w = (speed / wh.radius) * axle;
  }
  matchShaftSpeeds(world);
}

void Truck::matchShaftSpeeds(World& world) const {
  // Shaft speeds consistent with the wheels: solve each engaged coupling for
  // the one shaft whose speed is still unknown (differential, then gear box,
  // then torque converter); disengaged couplings leave their shaft as it is.
  std::vector<int> known(link_body_.size());
  for (std::size_t i = 0; i < link_body_.size(); ++i) known[i] = !shaft_links_[i];
  auto linkOf = [&](std::uint32_t body) {
    return static_cast<int>(std::find(link_body_.begin(), link_body_.end(), body) - link_body_.begin());
  };
  for (std::size_t pass = 0; pass < joint_names_.size(); ++pass) {
    bool progress = false;
    for (const auto& jn : joint_names_) {
      const Joint& j = world.joints()[jn.second];
      if (j.type != JointType::VelocityCoupling || j.max_torque == 0.0) continue;
      int unknown = -1, n_unknown = 0;
      double sum = 0.0;
      for (const CouplingTerm& term : j.terms) {
        const int li = linkOf(term.body);
        const Body& b = world.body(term.body);
        if (li >= static_cast<int>(link_body_.size()) || known[li]) {
          sum += term.coefficient * (b.pose.rot * term.axis).dot(b.w);
        } else {
          unknown = li;
          ++n_unknown;
        }
      }
      if (n_unknown != 1) continue;
      for (const CouplingTerm& term : j.terms) {
        if (term.body != link_body_[unknown]) continue;
        Body& b = world.body(term.body);
        const Vec3 shaft = b.pose.rot * b.shaft_axis.normalized();
        const double along = term.coefficient * (b.pose.rot * term.axis).dot(shaft);
        // Only the spin about the shaft changes: the chassis's pitch and yaw
        // that the shaft carries stay (all zero in setSpeed).
        if (std::abs(along) > 0.0) b.w += (-sum / along - b.w.dot(shaft)) * shaft;
      }
      known[unknown] = 1;
      progress = true;
    }
    if (!progress) break;
  }
}

void Truck::applyDriveTorque(World& w, double torque) const {
  if (!(std::fabs(torque) <= kMaxDriveTorque)) checkTruckTorques(torque, 0.0);  // throws
  if (engine_shaft_ < 0 || torque == 0.0) return;
  Body& shaft = w.body(static_cast<std::uint32_t>(engine_shaft_));
  const Vec3 m = torque * (shaft.pose.rot * shaft.shaft_axis.normalized());
  shaft.torque += m;
  w.body(chassis_).torque -= m;
}

std::uint32_t Truck::body(const std::string& link) const {
  for (std::size_t i = 0; i < links_.size(); ++i)
    if (links_[i] == link) return link_body_[i];
  throw std::out_of_range("truck has no link '" + link + "'");
}

std::uint32_t Truck::joint(const std::string& name) const {
  for (const auto& j : joint_names_)
    if (j.first == name) return j.second;
  throw std::out_of_range("truck has no joint '" + name + "'");
}

bool Truck::hasJoint(const std::string& name) const {
  for (const auto& j : joint_names_)
    if (j.first == name) return true;
  return false;
}

int Truck::removedDof() const {
  int n = 0;
  for (const auto& r : roles_) n += r.second;
  return n;
}

int Truck::constraintCount(TruckConstraintRole role) const {
  // Table 3 counts a suspension (prismatic + lock 1D) as one constraint.
  int n = 0;
  for (std::size_t k = 0; k < roles_.size(); ++k) {
    if (roles_[k].first != role) continue;
    const bool spring_row = role == TruckConstraintRole::Suspension && joint_names_[k].first.find("/spring") != std::string::npos;
    if (!spring_row) ++n;
  }
  return n;
}

void Truck::setBrakeTorque(World& w, double total) {
  checkTruckTorques(0.0, total);
  for (const Wheel& wh : wheels_) {
    Joint& j = w.joint(wh.joint);
    j.motor.enabled = total > 0.0;
    j.motor.target_speed = 0.0;
    j.motor.max_force = total / 6.0;
  }
  brake_torque_ = total;
}

bool Truck::hasGearBox() const {
  for (const auto& jn : joint_names_)
    if (jn.first == "gear_box") return true;
  return false;
}

void Truck::setGearEngaged(World& w, bool engaged) {
  for (const auto& jn : joint_names_) {
    if (jn.first != "gear_box") continue;
    w.joint(jn.second).max_torque = engaged ? kInfinity : 0.0;
    gear_engaged_ = engaged;
    // The engine is brought to the speed the gear asks for, as a driver does
    // before engaging: no clutch-dump impulse on the rear wheels.
    if (engaged) matchShaftSpeeds(w);
    return;
  }
  throw std::logic_error("Truck::setGearEngaged: the truck has no gear_box coupling");
}

Pose Truck::linkPose(const World& w, std::size_t i) const {
  if (i >= links_.size()) throw std::out_of_range("Truck::linkPose: no link " + std::to_string(i));
  if (link_is_shaft_[i] && link_parent_[i] >= 0)
    return linkPose(w, static_cast<std::size_t>(link_parent_[i])) * rel_to_parent_[i];
  return w.body(link_body_[i]).pose * body_to_link_[i];
}

double Truck::forwardSpeed(const World& w) const {
  const Body& c = w.body(chassis_);
  return c.v.dot(c.pose.rot * Vec3::UnitX());
}

double tyreGroundForce(const World& w, const std::vector<std::uint32_t>& tyres) {
  const std::uint32_t np = static_cast<std::uint32_t>(w.particles().size());
  double f = 0.0;
  for (const BodyContact& c : w.bodyContacts()) {
    if (c.a < np || c.b < np) continue;  // a particle against a body
    const std::uint32_t ba = c.a - np, bb = c.b - np;
    const bool a_tyre = std::find(tyres.begin(), tyres.end(), ba) != tyres.end();
    const bool b_tyre = std::find(tyres.begin(), tyres.end(), bb) != tyres.end();
    const bool a_static = !w.body(ba).dynamic(), b_static = !w.body(bb).dynamic();
    if ((a_tyre && b_static) || (b_tyre && a_static)) f += c.lambda[0];
  }
  return f / w.settings().h;
}

}  // namespace berm_sim
