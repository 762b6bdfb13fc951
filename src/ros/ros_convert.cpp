#include "berm_sim/ros/ros_convert.h"

#include <sensor_msgs/PointField.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

#include "berm_sim/assets/robot_model.h"
#include "berm_sim/core/world.h"
#include "berm_sim/study/truck.h"

namespace berm_sim {

namespace {

geometry_msgs::TransformStamped transform(const Pose& p, const std::string& parent, const std::string& child,
                                          const ros::Time& t) {
  geometry_msgs::TransformStamped ts;
  ts.header.stamp = t;
  ts.header.frame_id = parent;
  ts.child_frame_id = child;
  ts.transform.translation.x = p.pos.x();
  ts.transform.translation.y = p.pos.y();
  ts.transform.translation.z = p.pos.z();
  const Quat q = p.rot.normalized();
  ts.transform.rotation.x = q.x();
  ts.transform.rotation.y = q.y();
  ts.transform.rotation.z = q.z();
  ts.transform.rotation.w = q.w();
  return ts;
}

geometry_msgs::Point point(const Vec3& v) {
  geometry_msgs::Point p;
  p.x = v.x();
  p.y = v.y();
  p.z = v.z();
  return p;
}

std::size_t linkIndexOf(const ScenarioRun& run, const std::string& name) {
  const std::vector<std::string>& links = run.truck().links();
  return static_cast<std::size_t>(std::find(links.begin(), links.end(), name) - links.begin());
}

std::string fmtG(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

void WheelTrackers::update(const ScenarioRun& run) {
  const World& w = run.world();
  for (std::size_t k = 0; k < run.tyres().size() && k < touched.size(); ++k) {
    const Vec3& c = w.body(run.tyres()[k]).pose.pos;
    if (!touched[k] && run.tyreContacts()[k]) {
      touched[k] = 1;
      first_z[k] = c.z();
    }
    max_x[k] = std::max(max_x[k], c.x());
  }
}

bool isFrameLink(const ScenarioRun& run, const std::string& link) {
  const UrdfLink* l = run.model().findLink(link);
  return l && !l->has_inertial && !l->parent_joint.empty();
}

std::vector<geometry_msgs::TransformStamped> staticTransforms(const ScenarioRun& run, const FrameNames& f,
                                                              const ros::Time& t) {
  std::vector<geometry_msgs::TransformStamped> out{transform(Pose(), f.world, f.odom, t)};
  const RobotModel& m = run.model();
  for (const std::string& link : run.truck().links()) {
    if (!isFrameLink(run, link)) continue;
    const UrdfJoint& j = m.joint(m.link(link).parent_joint);
    out.push_back(transform(j.origin, j.parent, link, t));
  }
  return out;
}

std::vector<geometry_msgs::TransformStamped> linkTransforms(const ScenarioRun& run, const FrameNames& f,
                                                            const ros::Time& t) {
  const Truck& truck = run.truck();
  const World& w = run.world();
  const RobotModel& m = run.model();
  std::vector<geometry_msgs::TransformStamped> out;
  std::vector<Pose> poses(truck.links().size());
  for (std::size_t i = 0; i < poses.size(); ++i) poses[i] = truck.linkPose(w, i);
  out.push_back(transform(poses[0], f.odom, truck.links()[0], t));  // odom = world
  for (std::size_t i = 1; i < poses.size(); ++i) {
    const UrdfLink* l = m.findLink(truck.links()[i]);
    if (!l || l->parent_joint.empty() || !l->has_inertial) continue;  // frame links: /tf_static
    const std::string& parent = m.joint(l->parent_joint).parent;
    const std::size_t pi = linkIndexOf(run, parent);
    if (pi >= poses.size()) continue;
    out.push_back(transform(poses[pi].inverse() * poses[i], parent, truck.links()[i], t));
  }
  return out;
}

sensor_msgs::JointState jointState(const ScenarioRun& run, const ros::Time& t) {
  const Truck& truck = run.truck();
  const World& w = run.world();
  sensor_msgs::JointState js;
  js.header.stamp = t;
  for (const UrdfJoint& j : run.model().joints) {
    const bool rot = j.type == UrdfJointType::Revolute || j.type == UrdfJointType::Continuous;
    if (!rot && j.type != UrdfJointType::Prismatic) continue;
    const std::size_t pi = linkIndexOf(run, j.parent), ci = linkIndexOf(run, j.child);
    if (pi >= truck.links().size() || ci >= truck.links().size()) continue;
    const Pose parent = truck.linkPose(w, pi), child = truck.linkPose(w, ci);
    const Pose rel = j.origin.inverse() * (parent.inverse() * child);
    const Vec3 axis = (parent.rot * j.origin.rot) * j.axis.normalized();  // world
    const Body& bp = w.body(truck.body(j.parent));
    const Body& bc = w.body(truck.body(j.child));
    double q = 0.0, qd = 0.0;
    if (rot) {
      const Quat r = rel.rot.normalized();
      q = 2.0 * std::atan2(r.vec().dot(j.axis), r.w());
      if (q > M_PI) q -= 2.0 * M_PI;
      if (q < -M_PI) q += 2.0 * M_PI;
      qd = (bc.w - bp.w).dot(axis);
    } else {
      q = rel.pos.dot(j.axis);
      qd = (bc.pointVelocity(child.pos) - bp.pointVelocity(child.pos)).dot(axis);
    }
    js.name.push_back(j.name);
    js.position.push_back(q);
    js.velocity.push_back(qd);
  }
  return js;
}

nav_msgs::Odometry odometry(const ScenarioRun& run, const FrameNames& f, const ros::Time& t) {
  const Truck& truck = run.truck();
  const World& w = run.world();
  const std::size_t bi = linkIndexOf(run, f.base);
  const Pose base = truck.linkPose(w, bi < truck.links().size() ? bi : 0);
  const Body& b = w.body(truck.body(truck.links()[bi < truck.links().size() ? bi : 0]));
  const geometry_msgs::TransformStamped ts = transform(base, f.odom, f.base, t);
  nav_msgs::Odometry o;
  o.header = ts.header;
  o.child_frame_id = f.base;
  o.pose.pose.position.x = base.pos.x();
  o.pose.pose.position.y = base.pos.y();
  o.pose.pose.position.z = base.pos.z();
  o.pose.pose.orientation = ts.transform.rotation;
  const Quat inv = base.rot.normalized().conjugate();
  const Vec3 v = inv * b.pointVelocity(base.pos), om = inv * b.w;
  o.twist.twist.linear.x = v.x();
  o.twist.twist.linear.y = v.y();
  o.twist.twist.linear.z = v.z();
  o.twist.twist.angular.x = om.x();
  o.twist.twist.angular.y = om.y();
  o.twist.twist.angular.z = om.z();
  return o;
}

berm_sim::WheelStates wheelStates(const ScenarioRun& run, const WheelTrackers& tr, const ros::Time& t,
                                  const std::string& frame) {
  const World& w = run.world();
  const Truck& truck = run.truck();
  const ScenarioResult& part = run.partial();
  berm_sim::WheelStates ws;
  ws.header.stamp = t;
  ws.header.frame_id = frame;
  ws.run_time = run.time();
  ws.c1_x = part.lines.c1_x;
  ws.c2_x = part.lines.c2_applies ? part.lines.c2_x : std::numeric_limits<double>::quiet_NaN();
  const Body& chassis = w.body(truck.chassis());
  const std::uint32_t np = static_cast<std::uint32_t>(w.particles().size());
  const double h = w.settings().h;
  for (std::size_t k = 0; k < run.tyres().size(); ++k) {
    const std::uint32_t tb = run.tyres()[k];
    const Body& b = w.body(tb);
    berm_sim::WheelState s;
    s.name = k < part.wheels.size() ? part.wheels[k].name : std::to_string(k);
    s.centre = point(b.pose.pos);
    s.velocity.x = b.v.x();
    s.velocity.y = b.v.y();
    s.velocity.z = b.v.z();
    s.angular_speed = (chassis.pose.rot.conjugate() * (b.w - chassis.w)).y();
    Vec3 f = Vec3::Zero();
    for (const BodyContact& c : w.bodyContacts()) {
      const bool on_a = c.a == np + tb, on_b = c.b == np + tb;
      if (!on_a && !on_b) continue;
      const Vec3 imp = c.n * c.lambda[0] + c.t1 * c.lambda[1] + c.t2 * c.lambda[2];
      f += on_a ? imp : Vec3(-imp);
    }
    s.contact_force = f.norm() / h;
    s.berm_contact = run.tyreContacts()[k];
    s.climb = k < tr.touched.size() && tr.touched[k] ? std::max(0.0, b.pose.pos.z() - tr.first_z[k]) : 0.0;
    const double mx = k < tr.max_x.size() ? tr.max_x[k] : b.pose.pos.x();
    s.crossed_c1 = mx >= part.lines.c1_x;
    s.crossed_c2 = part.lines.c2_applies && mx >= part.lines.c2_x;
    ws.wheels.push_back(s);
  }
  return ws;
}

berm_sim::SolverReport solverStats(const ScenarioRun& run, const ros::Time& t) {
  const World& w = run.world();
  const StepStats& st = w.stats();
  berm_sim::SolverReport m;
  m.header.stamp = t;
  m.step = st.step;
  m.particles = static_cast<std::uint32_t>(w.particles().size());
  m.sphere_contacts = st.solve.sphere_contacts;
  m.body_contacts = st.solve.body_contacts;
  m.iterations = st.solve.iterations;
  m.residual = st.solve.residual;
  m.max_penetration = st.max_penetration;
  m.wall_per_step = st.wall_total_s;
  const StageTimes& s = st.stages;
  m.wall_prepare = s.prepare;
  m.wall_collide = s.collide;
  m.wall_rows = s.rows;
  m.wall_impact = s.impact;
  m.wall_forces = s.forces;
  m.wall_warm_start = s.warm_start;
  m.wall_colouring = s.colouring;
  m.wall_direct = s.direct;
  m.wall_sweeps = s.sweeps;
  m.wall_integrate = s.integrate;
  return m;
}

sensor_msgs::PointCloud2 particleCloud(const World& world, const ros::Time& t, const std::string& frame) {
  const Particles& p = world.particles();
  sensor_msgs::PointCloud2 pc;
  pc.header.stamp = t;
  pc.header.frame_id = frame;
  pc.height = 1;
  pc.width = static_cast<std::uint32_t>(p.size());
  const char* names[5] = {"x", "y", "z", "radius", "speed"};
  for (int i = 0; i < 5; ++i) {
    sensor_msgs::PointField f;
    f.name = names[i];
    f.offset = static_cast<std::uint32_t>(4 * i);
    f.datatype = sensor_msgs::PointField::FLOAT32;
    f.count = 1;
    pc.fields.push_back(f);
  }
  pc.is_bigendian = false;
  pc.point_step = 20;
  pc.row_step = pc.point_step * pc.width;
  pc.is_dense = true;
  pc.data.resize(static_cast<std::size_t>(pc.row_step));
  for (std::size_t i = 0; i < p.size(); ++i) {
    const float v[5] = {static_cast<float>(p.x[i].x()), static_cast<float>(p.x[i].y()), static_cast<float>(p.x[i].z()),
                        static_cast<float>(p.radius[i]), static_cast<float>(p.v[i].norm())};
    std::memcpy(&pc.data[20 * i], v, sizeof v);
  }
  return pc;
}

visualization_msgs::MarkerArray bermMarkers(const BermGeometry& g, const CriteriaLines& lines, const ros::Time& t,
                                            const std::string& frame) {
  visualization_msgs::MarkerArray a;
  visualization_msgs::Marker clear;  // the previous run's markers go first
  clear.header.stamp = t;
  clear.header.frame_id = frame;
  clear.action = visualization_msgs::Marker::DELETEALL;
  clear.pose.orientation.w = 1.0;
  a.markers.push_back(clear);
  auto base = [&](int id, const char* ns, int type) {
    visualization_msgs::Marker m;
    m.header.stamp = t;
    m.header.frame_id = frame;
    m.ns = ns;
    m.id = id;
    m.type = type;
    m.action = visualization_msgs::Marker::ADD;
    m.pose.orientation.w = 1.0;
    m.scale.x = 0.05;
    m.color.a = 1.0;
    return m;
  };
  const double w2 = 0.5 * g.baseWidth(), b2 = 0.5 * g.top_width, h = g.height;
  const std::vector<Vec3> profile = {{-w2, 0, 0}, {-b2, 0, h}, {b2, 0, h}, {w2, 0, 0}};
  visualization_msgs::Marker outline = base(0, "berm_outline", visualization_msgs::Marker::LINE_LIST);
  outline.color.r = 0.8f;
  outline.color.g = 0.7f;
  outline.color.b = 0.5f;
  for (double y : {0.0, g.length}) {
    for (std::size_t i = 0; i + 1 < profile.size(); ++i) {
      outline.points.push_back(point(profile[i] + Vec3(0, y, 0)));
      outline.points.push_back(point(profile[i + 1] + Vec3(0, y, 0)));
    }
  }
  for (const Vec3& c : profile) {
    outline.points.push_back(point(c));
    outline.points.push_back(point(c + Vec3(0, g.length, 0)));
  }
  a.markers.push_back(outline);
  auto line = [&](int id, const char* ns, double x, float r, float gr) {
    visualization_msgs::Marker m = base(id, ns, visualization_msgs::Marker::LINE_LIST);
    m.scale.x = 0.1;
    m.color.r = r;
    m.color.g = gr;
    m.points.push_back(point(Vec3(x, 0, 0.02)));
    m.points.push_back(point(Vec3(x, g.length, 0.02)));
    a.markers.push_back(m);
  };
  line(1, "c1_line", lines.c1_x, 0.1f, 0.9f);
  if (lines.c2_applies) line(2, "c2_line", lines.c2_x, 0.9f, 0.1f);
  return a;
}

berm_sim::RunResult runResultMsg(const ScenarioResult& r) {
  berm_sim::RunResult m;
  m.scenario = scenarioName(r.scenario);
  m.berm = r.berm;
  m.height_m = r.height_m;
  m.top_width_m = r.top_width_m;
  m.length_m = r.length_m;
  m.speed_kmh = r.speed_kmh;
  m.angle_deg = r.angle_deg;
  m.resolution = r.resolution;
  m.particles = static_cast<std::uint32_t>(r.particles);
  m.stopped = r.stopped;
  m.end_reason = r.end_reason;
  m.passed_c1 = r.criteria.passed_c1;
  m.passed_c2 = r.lines.c2_applies && r.criteria.passed_c2;
  m.c1_x_m = r.lines.c1_x;
  m.c2_x_m = r.lines.c2_x;
  m.max_wheel_x_m = r.criteria.max_wheel_x_m;
  m.max_wheel_pos_m = r.criteria.max_wheel_pos_m;
  m.max_climb_m = r.criteria.max_climb_m;
  m.stop_time_s = r.stop_time_s;
  m.stopping_distance_m = r.stopping_distance_m;
  m.wall_s = r.wall_s;
  m.json = scenarioJson(r);
  return m;
}

void cameraMessages(const Image& img, const Camera& cam, const ros::Time& t, sensor_msgs::Image& im,
                    sensor_msgs::CameraInfo& info, const std::string& optical_frame) {
  im.header.stamp = t;
  im.header.frame_id = optical_frame;
  im.width = static_cast<std::uint32_t>(img.width);
  im.height = static_cast<std::uint32_t>(img.height);
  im.encoding = "rgb8";
  im.is_bigendian = 0;
  im.step = 3 * im.width;
  im.data.resize(static_cast<std::size_t>(im.step) * im.height);
  for (std::size_t i = 0, n = static_cast<std::size_t>(img.width) * img.height; i < n; ++i)
    for (int k = 0; k < 3; ++k) im.data[3 * i + k] = img.rgba[4 * i + k];
  info.header = im.header;
  info.width = im.width;
  info.height = im.height;
  info.distortion_model = "plumb_bob";
  info.D.assign(5, 0.0);
  const double f = cam.focalPx(), cx = 0.5 * img.width, cy = 0.5 * img.height;
  info.K = {f, 0, cx, 0, f, cy, 0, 0, 1};
  info.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  info.P = {f, 0, cx, 0, 0, f, cy, 0, 0, 0, 1, 0};
}

std::vector<geometry_msgs::TransformStamped> cameraTransforms(const Camera& cam, const FrameNames& f,
                                                              const ros::Time& t) {
  const Vec3 fwd = (cam.target - cam.eye).normalized();
  const Vec3 left = cam.up.cross(fwd).normalized();
  Mat3 r;
  r.col(0) = fwd;
  r.col(1) = left;
  r.col(2) = fwd.cross(left);
  Pose body;
  body.pos = cam.eye;
  body.rot = Quat(r);
  // REP 103: optical z = body x, optical x = -body y, optical y = -body z.
  Mat3 o;
  o.col(0) = Vec3(0, -1, 0);
  o.col(1) = Vec3(0, 0, -1);
  o.col(2) = Vec3(1, 0, 0);
  Pose optical;
  optical.rot = Quat(o);
  return {transform(body, f.world, f.camera, t), transform(optical, f.camera, f.camera_optical, t)};
}

std::string defaultBagName(const std::string& dir, const std::string& scenario, const std::string& berm, double height, double speed_kmh) {
  return dir + "/" + scenario + "_" + berm + "_H" + fmtG(height) + "_" + fmtG(speed_kmh) + "kmh.bag";
}

std::string resetBagName(const std::string& bag, int n) {
  std::string stem = bag;
  if (stem.size() > 4 && stem.compare(stem.size() - 4, 4, ".bag") == 0) stem.resize(stem.size() - 4);
  const std::size_t r = stem.rfind("_reset");
  if (r != std::string::npos && stem.find_first_not_of("0123456789", r + 6) == std::string::npos) stem.resize(r);
  return stem + "_reset" + std::to_string(n) + ".bag";
}

bool recordsTopic(const std::vector<std::string>& list, const std::string& topic) {
  if (list.empty()) return true;
  const std::string last = topic.substr(topic.rfind('/') + 1);
  for (const std::string& s : list)
    if (s == topic || s == last || "/" + s == topic) return true;
  return false;
}

}  // namespace berm_sim
