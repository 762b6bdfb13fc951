// URDF -> RobotModel with urdfdom, plus the checks urdfdom does not make.
//
// urdfdom (bookworm: 3.0.1) reports problems only through console_bridge and
// is permissive: a bad <collision> or <visual> is dropped, a bad <inertial>
// is reset, and parsing carries on. Hence three stages here:
//   1. a structural pre-check of the XML with TinyXML (the XML library
//      urdfdom itself uses) that names the element and its line;
//   2. urdfdom, with a console_bridge handler that captures what it logs:
//      any error is fatal;
//   3. validation of the values (mass, inertia, axis, limits, sizes, meshes).
#include <console_bridge/console.h>
#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <locale>
#include <map>
#include <mutex>
#include <regex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "berm_sim/assets/asset_error.h"
#include "berm_sim/assets/package_path.h"
#include "berm_sim/assets/robot_model.h"
#include "berm_sim/core/body.h"

namespace fs = std::filesystem;

namespace berm_sim {

// --------------------------------------------------------------- RobotModel

const char* toString(UrdfJointType type) {
  switch (type) {
    case UrdfJointType::Fixed: return "fixed";
    case UrdfJointType::Revolute: return "revolute";
    case UrdfJointType::Continuous: return "continuous";
    case UrdfJointType::Prismatic: return "prismatic";
    case UrdfJointType::Floating: return "floating";
    case UrdfJointType::Planar: return "planar";
  }
  return "?";
}

int RobotModel::linkIndex(const std::string& n) const {
  for (std::size_t i = 0; i < links.size(); ++i) {
    if (links[i].name == n) return static_cast<int>(i);
  }
  return -1;
}

int RobotModel::jointIndex(const std::string& n) const {
  for (std::size_t i = 0; i < joints.size(); ++i) {
    if (joints[i].name == n) return static_cast<int>(i);
  }
  return -1;
}

const UrdfLink* RobotModel::findLink(const std::string& n) const {
  const int i = linkIndex(n);
  return i < 0 ? nullptr : &links[static_cast<std::size_t>(i)];
}

const UrdfJoint* RobotModel::findJoint(const std::string& n) const {
  const int i = jointIndex(n);
  return i < 0 ? nullptr : &joints[static_cast<std::size_t>(i)];
}

const UrdfLink& RobotModel::link(const std::string& n) const {
  const UrdfLink* l = findLink(n);
  if (l == nullptr) throw std::out_of_range("robot '" + name + "' has no link '" + n + "'");
  return *l;
}

const UrdfJoint& RobotModel::joint(const std::string& n) const {
  const UrdfJoint* j = findJoint(n);
  if (j == nullptr) throw std::out_of_range("robot '" + name + "' has no joint '" + n + "'");
  return *j;
}

double RobotModel::totalMass() const {
  double m = 0.0;
  for (const UrdfLink& l : links) m += l.mass;
  return m;
}

namespace {

const char* const kJointTypes = "fixed, revolute, continuous, prismatic, floating, planar";

std::string fmt(double v) {
  std::ostringstream os;
  os.imbue(std::locale::classic());
  os << v;
  return os.str();
}

std::string fmt(const Vec3& v) { return fmt(v.x()) + " " + fmt(v.y()) + " " + fmt(v.z()); }

std::string inQuotes(const std::string& s) { return "'" + s + "'"; }

std::string lineOf(const TiXmlNode* n) {
  return n != nullptr && n->Row() > 0 ? " (line " + std::to_string(n->Row()) + ")" : std::string();
}

std::string attr(const TiXmlElement* e, const char* name) {
  const char* v = e->Attribute(name);
  return v == nullptr ? std::string() : std::string(v);
}

/// Element label of the i-th (0-based) of `count` <visual>/<collision>.
std::string geometryLabel(const std::string& link, const std::string& tag, std::size_t i,
                          std::size_t count, const std::string& name) {
  std::string s = "link " + inQuotes(link) + " <" + tag;
  if (!name.empty()) s += " name=" + inQuotes(name);
  s += ">";
  if (count > 1) s += "[" + std::to_string(i + 1) + "]";
  return s;
}

bool parseNumber(const std::string& text, double& out) {
  std::istringstream is(text);
  is.imbue(std::locale::classic());
  is >> out;
  if (is.fail()) return false;
  is >> std::ws;
  return is.eof() && std::isfinite(out);
}

// ------------------------------------------------------ stage 1: pre-check

class XmlPreCheck {
 public:
  explicit XmlPreCheck(const std::string& file) : file_(file) {}

  std::vector<std::string> joint_order;  // joint names in document order

 private:
  std::map<std::string, std::string> parent_link_;  // child link -> parent link

 public:

  void run(const std::string& xml) {
    TiXmlDocument doc;
    doc.Parse(xml.c_str(), nullptr, TIXML_ENCODING_UTF8);
    if (doc.Error()) {
      std::string where = "XML";
      if (doc.ErrorRow() > 0) {
        where += " line " + std::to_string(doc.ErrorRow()) + ", column " +
                 std::to_string(doc.ErrorCol());
      }
      throw AssetError(file_, where, std::string("malformed XML: ") + doc.ErrorDesc());
    }
    const TiXmlElement* robot = doc.RootElement();
    if (robot == nullptr) throw AssetError(file_, "XML", "no root element (empty document?)");
    if (std::string(robot->Value()) != "robot") {
      fail("<" + std::string(robot->Value()) + ">", robot,
           "the root element must be <robot>");
    }
    if (attr(robot, "name").empty()) fail("<robot>", robot, "missing name attribute");

    std::map<std::string, const TiXmlElement*> links;
    for (const TiXmlElement* l = robot->FirstChildElement("link"); l != nullptr;
         l = l->NextSiblingElement("link")) {
      const std::string name = attr(l, "name");
      if (name.empty()) fail("<link>", l, "missing name attribute");
      auto ins = links.emplace(name, l);
      if (!ins.second) {
        fail("link " + inQuotes(name), l,
             "defined twice (first at line " + std::to_string(ins.first->second->Row()) + ")");
      }
      checkLink(name, l);
    }
    if (links.empty()) fail("<robot>", robot, "no <link> elements");

    std::map<std::string, const TiXmlElement*> joints;
    std::map<std::string, std::string> parent_of;  // child link -> joint
    for (const TiXmlElement* j = robot->FirstChildElement("joint"); j != nullptr;
         j = j->NextSiblingElement("joint")) {
      const std::string name = attr(j, "name");
      if (name.empty()) fail("<joint>", j, "missing name attribute");
      auto ins = joints.emplace(name, j);
      if (!ins.second) {
        fail("joint " + inQuotes(name), j,
             "defined twice (first at line " + std::to_string(ins.first->second->Row()) + ")");
      }
      joint_order.push_back(name);
      const std::string child = checkJoint(name, j, links);
      auto p = parent_of.emplace(child, name);
      if (!p.second) {
        fail("joint " + inQuotes(name) + " <child>", j,
             "link " + inQuotes(child) + " is already the child of joint " + inQuotes(p.first->second) +
                 " (a link has at most one parent)");
      }
      parent_link_[child] = attr(j->FirstChildElement("parent"), "link");
    }
    checkNoLoop(joints, parent_of);
  }

  /// Refuses joints that close a loop (a -> b -> a): urdfdom would find no
  /// root, and the shared pointers its tree keeps between the loop's links
  /// would never be freed (LeakSanitizer, issue #30). Each link's parent
  /// chain is walked once (0 unseen, 1 on the current walk, 2 done), so this
  /// is linear in the links.
  void checkNoLoop(const std::map<std::string, const TiXmlElement*>& joints,
                   const std::map<std::string, std::string>& parent_of) const {
    std::map<std::string, int> state;
    for (const auto& start : parent_link_) {
      std::vector<std::string> walk;
      std::string at = start.first;
      while (state[at] == 0) {
        state[at] = 1;
        walk.push_back(at);
        const auto up = parent_link_.find(at);
        if (up == parent_link_.end()) break;
        at = up->second;
        if (state[at] == 1) {
          std::string loop = inQuotes(at);
          for (auto it = std::find(walk.begin(), walk.end(), at) + 1; it != walk.end(); ++it) loop += " -> " + inQuotes(*it);
          const std::string& joint = parent_of.at(walk.back());
          fail("joint " + inQuotes(joint), joints.at(joint),
               "the joints form a loop (each link, then its parent): " + loop + " -> " + inQuotes(at) +
                   " (a tree has no loops; close loops with "
               "truck.yaml's loop_joints)");
        }
      }
      for (const std::string& l : walk) state[l] = 2;
    }
  }

 private:
  [[noreturn]] void fail(const std::string& element, const TiXmlNode* at,
                         const std::string& message) const {
    throw AssetError(file_, element, message + lineOf(at));
  }

  void number(const TiXmlElement* e, const char* name, const std::string& element,
              bool required) const {
    const char* v = e->Attribute(name);
    if (v == nullptr) {
      if (required) fail(element, e, std::string("missing attribute '") + name + "'");
      return;
    }
    double d = 0.0;
    if (!parseNumber(v, d)) {
      fail(element, e, std::string("attribute ") + name + "=\"" + v + "\" is not a finite number");
    }
  }

  void vector3(const TiXmlElement* e, const char* name, const std::string& element,
               bool required) const {
    const char* v = e->Attribute(name);
    if (v == nullptr) {
      if (required) fail(element, e, std::string("missing attribute '") + name + "'");
      return;
    }
    std::istringstream is(v);
    std::string tok;
    int n = 0;
    bool ok = true;
    while (is >> tok) {
      double d = 0.0;
      ok = ok && parseNumber(tok, d);
      ++n;
    }
    if (!ok || n != 3) {
      fail(element, e, std::string("attribute ") + name + "=\"" + v +
                           "\" is not three finite numbers");
    }
  }

  void origin(const TiXmlElement* parent, const std::string& element) const {
    const TiXmlElement* o = parent->FirstChildElement("origin");
    if (o == nullptr) return;
    vector3(o, "xyz", element + "<origin>", false);
    vector3(o, "rpy", element + "<origin>", false);
  }

  void checkLink(const std::string& name, const TiXmlElement* l) const {
    const std::string base = "link " + inQuotes(name);
    if (const TiXmlElement* in = l->FirstChildElement("inertial")) {
      const std::string el = base + " <inertial>";
      origin(in, el);
      const TiXmlElement* mass = in->FirstChildElement("mass");
      if (mass == nullptr) fail(el, in, "missing <mass>");
      number(mass, "value", el + "<mass>", true);
      const TiXmlElement* inertia = in->FirstChildElement("inertia");
      if (inertia == nullptr) fail(el, in, "missing <inertia>");
      for (const char* a : {"ixx", "ixy", "ixz", "iyy", "iyz", "izz"}) {
        number(inertia, a, el + "<inertia>", true);
      }
    }
    for (const char* tag : {"visual", "collision"}) {
      std::size_t count = 0;
      for (const TiXmlElement* g = l->FirstChildElement(tag); g != nullptr;
           g = g->NextSiblingElement(tag)) {
        ++count;
      }
      std::size_t i = 0;
      for (const TiXmlElement* g = l->FirstChildElement(tag); g != nullptr;
           g = g->NextSiblingElement(tag), ++i) {
        const std::string el = geometryLabel(name, tag, i, count, attr(g, "name"));
        origin(g, el);
        const TiXmlElement* geom = g->FirstChildElement("geometry");
        if (geom == nullptr) fail(el, g, "missing <geometry>");
        const TiXmlElement* shape = geom->FirstChildElement();
        if (shape == nullptr) fail(el + "<geometry>", geom, "empty <geometry>");
        const std::string kind = shape->Value();
        const std::string sel = el + "<geometry><" + kind + ">";
        if (kind == "box") {
          vector3(shape, "size", sel, true);
        } else if (kind == "cylinder") {
          number(shape, "radius", sel, true);
          number(shape, "length", sel, true);
        } else if (kind == "sphere") {
          number(shape, "radius", sel, true);
        } else if (kind == "mesh") {
          if (attr(shape, "filename").empty()) fail(sel, shape, "missing attribute 'filename'");
          vector3(shape, "scale", sel, false);
        } else {
          fail(sel, shape, "unknown geometry <" + kind + "> (expected box, cylinder, sphere or mesh)");
        }
      }
    }
  }

  // Returns the child link.
  std::string checkJoint(const std::string& name, const TiXmlElement* j,
                         const std::map<std::string, const TiXmlElement*>& links) const {
    const std::string base = "joint " + inQuotes(name);
    const char* type = j->Attribute("type");
    if (type == nullptr) {
      fail(base, j, std::string("missing attribute 'type' (expected ") + kJointTypes + ")");
    }
    static const std::set<std::string> known = {"fixed",     "revolute", "continuous",
                                                "prismatic", "floating", "planar"};
    if (known.count(type) == 0) {
      fail(base, j, std::string("unknown type '") + type + "' (expected " + kJointTypes + ")");
    }
    std::string ends[2];
    const char* tags[2] = {"parent", "child"};
    for (int k = 0; k < 2; ++k) {
      const TiXmlElement* e = j->FirstChildElement(tags[k]);
      const std::string el = base + " <" + tags[k] + ">";
      if (e == nullptr) fail(base, j, std::string("missing <") + tags[k] + ">");
      ends[k] = attr(e, "link");
      if (ends[k].empty()) fail(el, e, "missing attribute 'link'");
      if (links.count(ends[k]) == 0) fail(el, e, "link " + inQuotes(ends[k]) + " is not defined");
    }
    if (ends[0] == ends[1]) fail(base, j, "parent and child are the same link " + inQuotes(ends[0]));
    origin(j, base + " ");
    const std::string t = type;
    if (const TiXmlElement* axis = j->FirstChildElement("axis")) {
      // urdfdom reads an <axis> without xyz as (0, 0, 0), not as the default
      // (1, 0, 0) that an absent <axis> gives.
      const bool uses_axis = t == "revolute" || t == "continuous" || t == "prismatic" || t == "planar";
      if (uses_axis && axis->Attribute("xyz") == nullptr) {
        fail(base + " <axis>", axis,
             "missing attribute 'xyz' (urdfdom would read it as 0 0 0; leave out <axis> for the "
             "default 1 0 0)");
      }
      vector3(axis, "xyz", base + " <axis>", false);
    }
    const TiXmlElement* limit = j->FirstChildElement("limit");
    if (limit == nullptr && (t == "revolute" || t == "prismatic")) {
      fail(base, j, "a " + t + " joint needs a <limit> (lower, upper, effort, velocity)");
    }
    if (limit != nullptr) {
      number(limit, "lower", base + " <limit>", false);
      number(limit, "upper", base + " <limit>", false);
      number(limit, "effort", base + " <limit>", true);
      number(limit, "velocity", base + " <limit>", true);
    }
    if (const TiXmlElement* dyn = j->FirstChildElement("dynamics")) {
      number(dyn, "damping", base + " <dynamics>", false);
      number(dyn, "friction", base + " <dynamics>", false);
    }
    return ends[1];
  }

  const std::string& file_;
};

// -------------------------------------------------------- stage 2: urdfdom

class CaptureHandler : public console_bridge::OutputHandler {
 public:
  std::vector<std::string> errors, warnings;
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR) {
      errors.push_back(text);
    } else if (level == console_bridge::CONSOLE_BRIDGE_LOG_WARN) {
      warnings.push_back(text);
    }
  }
};

/// "link 'x'" / "joint 'x'" from urdfdom's "... Link [x] ..." wording, else "<robot>".
std::string elementFromUrdfdom(const std::vector<std::string>& messages) {
  static const std::regex re(R"((link|joint)\s*\[([^\]]*)\])", std::regex::icase);
  for (const std::string& m : messages) {
    std::smatch sm;
    if (std::regex_search(m, sm, re)) {
      std::string kind = sm[1].str();
      std::transform(kind.begin(), kind.end(), kind.begin(),
                     [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
      return kind + " " + inQuotes(sm[2].str());
    }
  }
  return "<robot>";
}

urdf::ModelInterfaceSharedPtr parseWithUrdfdom(const std::string& xml, const std::string& file,
                                               std::vector<std::string>& warnings) {
  // console_bridge's handler is process-wide: one parse at a time.
  static std::mutex mutex;
  std::lock_guard<std::mutex> lock(mutex);
  CaptureHandler handler;
  urdf::ModelInterfaceSharedPtr model;
  std::string exception;
  {
    // Installs the handler (errors and warnings pass the level filter) and
    // restores the previous handler and level however the parse ends.
    struct Install {
      console_bridge::LogLevel old_level = console_bridge::getLogLevel();
      explicit Install(CaptureHandler* h) {
        console_bridge::setLogLevel(console_bridge::CONSOLE_BRIDGE_LOG_WARN);
        console_bridge::useOutputHandler(h);
      }
      ~Install() {
        console_bridge::restorePreviousOutputHandler();
        console_bridge::setLogLevel(old_level);
      }
    } install(&handler);
    try {
      model = urdf::parseURDF(xml);
    } catch (const std::exception& e) {
      exception = e.what();
    } catch (...) {
      exception = "unknown exception";
    }
  }

  if (!exception.empty()) handler.errors.push_back(exception);
  if (!handler.errors.empty() || !model) {
    std::string msg = "urdfdom rejected the file";
    if (handler.errors.empty()) {
      msg += " (it gave no reason)";
    } else {
      msg += ": ";
      for (std::size_t i = 0; i < handler.errors.size(); ++i) {
        if (i > 0) msg += "; ";
        msg += handler.errors[i];
      }
    }
    throw AssetError(file, elementFromUrdfdom(handler.errors), msg);
  }
  for (const std::string& w : handler.warnings) warnings.push_back(file + ": urdfdom: " + w);
  return model;
}

// ------------------------------------------------------ stage 3: validation

Pose toPose(const urdf::Pose& p) {
  Pose out;
  out.pos = Vec3(p.position.x, p.position.y, p.position.z);
  Quat q(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z);
  out.rot = q.norm() > 0.0 ? q.normalized() : Quat::Identity();
  return out;
}

Vec3 toVec3(const urdf::Vector3& v) { return Vec3(v.x, v.y, v.z); }

class Converter {
 public:
  Converter(const std::string& file, RobotModel& model) : file_(file), model_(model) {}

  UrdfLink link(const urdf::Link& in) {
    UrdfLink out;
    out.name = in.name;
    const std::string base = "link " + inQuotes(in.name);
    if (in.inertial) {
      const urdf::Inertial& ine = *in.inertial;
      out.has_inertial = true;
      if (!std::isfinite(ine.mass) || ine.mass <= 0.0) {
        throw AssetError(file_, base + " <inertial><mass>",
                         "mass must be positive, got " + fmt(ine.mass));
      }
      out.mass = ine.mass;
      out.com = toPose(ine.origin);
      Mat3 I;
      I << ine.ixx, ine.ixy, ine.ixz, ine.ixy, ine.iyy, ine.iyz, ine.ixz, ine.iyz, ine.izz;
      const std::string problem = checkInertia(I);
      if (!problem.empty()) {
        throw AssetError(file_, base + " <inertial><inertia>",
                         problem + " (ixx=" + fmt(ine.ixx) + " ixy=" + fmt(ine.ixy) +
                             " ixz=" + fmt(ine.ixz) + " iyy=" + fmt(ine.iyy) +
                             " iyz=" + fmt(ine.iyz) + " izz=" + fmt(ine.izz) + ")");
      }
      const Mat3 R = out.com.rot.toRotationMatrix();
      out.inertia = R * I * R.transpose();
      out.inertia = 0.5 * (out.inertia + out.inertia.transpose());
    }
    for (std::size_t i = 0; i < in.visual_array.size(); ++i) {
      const urdf::Visual& v = *in.visual_array[i];
      out.visuals.push_back(geometry(v.geometry, v.origin, v.name,
                                     geometryLabel(in.name, "visual", i, in.visual_array.size(), v.name)));
    }
    for (std::size_t i = 0; i < in.collision_array.size(); ++i) {
      const urdf::Collision& c = *in.collision_array[i];
      out.collisions.push_back(geometry(
          c.geometry, c.origin, c.name,
          geometryLabel(in.name, "collision", i, in.collision_array.size(), c.name)));
    }
    if (!out.has_inertial && !out.collisions.empty()) {
      throw AssetError(file_, base,
                       "has a <collision> but no <inertial>: a massless link cannot collide "
                       "(add an <inertial> or move the <collision> to a link with mass)");
    }
    return out;
  }

  UrdfJoint joint(const urdf::Joint& in) {
    UrdfJoint out;
    out.name = in.name;
    const std::string base = "joint " + inQuotes(in.name);
    switch (in.type) {
      case urdf::Joint::FIXED: out.type = UrdfJointType::Fixed; break;
      case urdf::Joint::REVOLUTE: out.type = UrdfJointType::Revolute; break;
      case urdf::Joint::CONTINUOUS: out.type = UrdfJointType::Continuous; break;
      case urdf::Joint::PRISMATIC: out.type = UrdfJointType::Prismatic; break;
      case urdf::Joint::FLOATING: out.type = UrdfJointType::Floating; break;
      case urdf::Joint::PLANAR: out.type = UrdfJointType::Planar; break;
      default:
        throw AssetError(file_, base, std::string("unknown type (expected ") + kJointTypes + ")");
    }
    out.parent = in.parent_link_name;
    out.child = in.child_link_name;
    out.origin = toPose(in.parent_to_joint_origin_transform);

    const Vec3 axis = toVec3(in.axis);
    const bool uses_axis = out.type == UrdfJointType::Revolute ||
                           out.type == UrdfJointType::Continuous ||
                           out.type == UrdfJointType::Prismatic ||
                           out.type == UrdfJointType::Planar;
    const double n = axis.norm();
    if (uses_axis) {
      if (!std::isfinite(n) || n < 1e-9) {
        throw AssetError(file_, base + " <axis>",
                         "axis must have a non-zero length, got xyz='" + fmt(axis) + "'");
      }
      if (std::abs(n - 1.0) > 1e-9) {
        model_.warnings.push_back(file_ + ": " + base + " <axis>: axis '" + fmt(axis) +
                                  "' normalised to unit length");
      }
      out.axis = axis / n;
    } else {
      out.axis = (std::isfinite(n) && n >= 1e-9) ? Vec3(axis / n) : Vec3(Vec3::UnitX());
    }

    const double inf = std::numeric_limits<double>::infinity();
    out.lower = -inf;
    out.upper = inf;
    out.effort = inf;
    out.velocity = inf;
    if (in.limits) {
      const urdf::JointLimits& lim = *in.limits;
      if (lim.effort < 0.0) {
        throw AssetError(file_, base + " <limit>",
                         "effort must not be negative, got " + fmt(lim.effort));
      }
      if (lim.velocity < 0.0) {
        throw AssetError(file_, base + " <limit>",
                         "velocity must not be negative, got " + fmt(lim.velocity));
      }
      out.effort = lim.effort;
      out.velocity = lim.velocity;
      if (out.type == UrdfJointType::Revolute || out.type == UrdfJointType::Prismatic) {
        if (lim.lower > lim.upper) {
          throw AssetError(file_, base + " <limit>",
                           "lower " + fmt(lim.lower) + " is above upper " + fmt(lim.upper));
        }
        out.has_limits = true;
        out.lower = lim.lower;
        out.upper = lim.upper;
      }
    }
    if (in.dynamics) {
      out.damping = in.dynamics->damping;
      out.friction = in.dynamics->friction;
    }
    return out;
  }

 private:
  UrdfGeometry geometry(const urdf::GeometrySharedPtr& g, const urdf::Pose& origin,
                        const std::string& name, const std::string& label) {
    if (!g) throw AssetError(file_, label, "missing <geometry>");
    UrdfGeometry out;
    out.name = name;
    out.origin = toPose(origin);
    switch (g->type) {
      case urdf::Geometry::BOX: {
        const auto& b = static_cast<const urdf::Box&>(*g);
        out.kind = UrdfGeometryKind::Box;
        out.size = toVec3(b.dim);
        if (!(out.size.array() > 0.0).all() || !out.size.allFinite()) {
          throw AssetError(file_, label + "<geometry><box>",
                           "size must be positive, got '" + fmt(out.size) + "'");
        }
        break;
      }
      case urdf::Geometry::CYLINDER: {
        const auto& c = static_cast<const urdf::Cylinder&>(*g);
        out.kind = UrdfGeometryKind::Cylinder;
        out.radius = c.radius;
        out.length = c.length;
        if (!(c.radius > 0.0) || !(c.length > 0.0) || !std::isfinite(c.radius) ||
            !std::isfinite(c.length)) {
          throw AssetError(file_, label + "<geometry><cylinder>",
                           "radius and length must be positive, got radius " + fmt(c.radius) +
                               ", length " + fmt(c.length));
        }
        break;
      }
      case urdf::Geometry::SPHERE: {
        const auto& s = static_cast<const urdf::Sphere&>(*g);
        out.kind = UrdfGeometryKind::Sphere;
        out.radius = s.radius;
        if (!(s.radius > 0.0) || !std::isfinite(s.radius)) {
          throw AssetError(file_, label + "<geometry><sphere>",
                           "radius must be positive, got " + fmt(s.radius));
        }
        break;
      }
      case urdf::Geometry::MESH: {
        const auto& m = static_cast<const urdf::Mesh&>(*g);
        const std::string el = label + "<geometry><mesh>";
        out.kind = UrdfGeometryKind::Mesh;
        out.mesh_uri = m.filename;
        out.mesh_scale = toVec3(m.scale);
        if (!(out.mesh_scale.array() > 0.0).all() || !out.mesh_scale.allFinite()) {
          throw AssetError(file_, el,
                           "scale must be positive, got '" + fmt(out.mesh_scale) + "'");
        }
        out.mesh_file = resolveUri(m.filename, file_, el);
        std::error_code ec;
        if (!fs::is_regular_file(out.mesh_file, ec)) {
          throw AssetError(file_, el,
                           "mesh file not found: '" + out.mesh_file + "' (from '" + m.filename + "')");
        }
        break;
      }
      default:
        throw AssetError(file_, label + "<geometry>", "unsupported geometry type");
    }
    return out;
  }

  const std::string& file_;
  RobotModel& model_;
};

}  // namespace

RobotModel loadUrdfString(const std::string& xml, const std::string& name_for_errors) {
  const std::string& file = name_for_errors;
  XmlPreCheck pre(file);
  pre.run(xml);

  RobotModel model;
  model.source = file;
  urdf::ModelInterfaceSharedPtr um = parseWithUrdfdom(xml, file, model.warnings);
  model.name = um->getName();
  urdf::LinkConstSharedPtr root = um->getRoot();
  if (!root) throw AssetError(file, "<robot>", "no root link");
  model.root_link = root->name;

  Converter conv(file, model);
  // Child joints of each link, in document order.
  std::map<std::string, std::vector<const urdf::Joint*>> children;
  for (const std::string& jn : pre.joint_order) {
    urdf::JointConstSharedPtr j = um->getJoint(jn);
    if (!j) throw AssetError(file, "joint " + inQuotes(jn), "dropped by urdfdom");
    children[j->parent_link_name].push_back(j.get());
  }
  // Depth-first from the root; an explicit stack keeps deep chains safe.
  std::vector<std::pair<const urdf::Joint*, std::string>> stack;  // (parent joint, link)
  stack.emplace_back(nullptr, root->name);
  while (!stack.empty()) {
    auto [pj, link_name] = stack.back();
    stack.pop_back();
    urdf::LinkConstSharedPtr l = um->getLink(link_name);
    if (!l) throw AssetError(file, "link " + inQuotes(link_name), "dropped by urdfdom");
    UrdfLink link = conv.link(*l);
    if (pj != nullptr) {
      link.parent_joint = pj->name;
      model.joints.push_back(conv.joint(*pj));
    }
    const auto& cj = children[link_name];
    for (const urdf::Joint* j : cj) link.child_joints.push_back(j->name);
    model.links.push_back(std::move(link));
    for (auto it = cj.rbegin(); it != cj.rend(); ++it) stack.emplace_back(*it, (*it)->child_link_name);
  }
  if (model.links.size() != um->links_.size()) {
    std::string unreached;
    for (const auto& kv : um->links_) {
      if (model.linkIndex(kv.first) < 0) unreached += (unreached.empty() ? "" : ", ") + inQuotes(kv.first);
    }
    throw AssetError(file, "<robot>",
                     "links not connected to the root " + inQuotes(model.root_link) + ": " + unreached);
  }
  return model;
}

RobotModel loadUrdf(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw AssetError(path, "", "URDF file not found");
  if (fs::is_directory(path, ec)) throw AssetError(path, "", "is a folder, not a URDF file");
  // Checked before opening: a FIFO would block the open until a writer came,
  // and /dev/zero would be read until memory ran out.
  if (!fs::is_regular_file(path, ec)) throw AssetError(path, "", "is not a regular file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw AssetError(path, "", "URDF file cannot be read");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw AssetError(path, "", "error while reading the URDF file");
  return loadUrdfString(ss.str(), path);
}

}  // namespace berm_sim
