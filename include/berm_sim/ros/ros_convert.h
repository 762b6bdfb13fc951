// Conversions from a ScenarioRun to ROS messages (berm_sim_node): tf frames,
// joint states, wheel states, the particle cloud, berm markers, the result.
//
// Frames (REP 103/105; names from the node's world_frame, odom_frame and
// base_frame parameters, FrameNames): `world` (fixed, the berm frame of
// scenario.h: x toward and across the berm, y along it, z up) -> `odom`
// (static identity: the simulation's odometry is exact) -> `chassis` (the
// URDF root link, moving) -> every other URDF link by its parent link;
// `base_link` is the URDF's massless frame link on the chassis (identity,
// on /tf_static with every other frame link). nav_msgs/Odometry gives the
// base frame's pose in odom and its twist in the base frame.
#pragma once

#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>
#include <ros/time.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/JointState.h>
#include <sensor_msgs/PointCloud2.h>
#include <visualization_msgs/MarkerArray.h>

#include <string>
#include <vector>

#include "berm_sim/RunResult.h"
#include "berm_sim/SolverReport.h"
#include "berm_sim/WheelStates.h"
#include "berm_sim/render/camera.h"
#include "berm_sim/render/image.h"
#include "berm_sim/study/scenario.h"

namespace berm_sim {

/// Per tyre, over a run: the height at its first berm contact and the
/// largest x reached (climb and C1/C2 crossing in ~wheel_states).
struct WheelTrackers {
  explicit WheelTrackers(std::size_t n = 0) : first_z(n, 0.0), max_x(n, -1e300), touched(n, 0) {}
  void update(const ScenarioRun& run);
  std::vector<double> first_z, max_x;
  std::vector<char> touched;
};

/// The node's frame names (parameters world_frame, odom_frame, base_frame;
/// base must name a link of the truck's URDF).
struct FrameNames {
  std::string world = "world", odom = "odom", base = "base_link";
  /// The render camera (REP 103 body axes: x along the view, y left, z up)
  /// and its optical frame (z along the view, x right, y down) of the images.
  std::string camera = "render_camera", camera_optical = "render_camera_optical";
};

/// True for a URDF frame link (no <inertial>: base_link), whose fixed
/// transform from its parent goes to /tf_static.
bool isFrameLink(const ScenarioRun& run, const std::string& link);
/// The static frames: world -> odom (identity) and every frame link from
/// its parent (chassis -> base_link, identity).
std::vector<geometry_msgs::TransformStamped> staticTransforms(const ScenarioRun& run, const FrameNames& f,
                                                              const ros::Time& t);
/// odom -> the URDF root link (chassis) and every other link (frame links
/// apart) from its parent link: one TFMessage's worth.
std::vector<geometry_msgs::TransformStamped> linkTransforms(const ScenarioRun& run, const FrameNames& f,
                                                            const ros::Time& t);
/// The URDF's moving joints (revolute, continuous, prismatic) at their
/// positions relative to the zero configuration (rad or m) and their rates
/// (rad/s or m/s: the child's motion relative to the parent about / along
/// the joint axis). The shafts' positions stay 0 (their links do not turn
/// in /tf), their rates are the shafts' spin.
sensor_msgs::JointState jointState(const ScenarioRun& run, const ros::Time& t);
/// The base frame's pose in odom and its twist (linear velocity of the
/// base frame's origin, angular velocity) in the base frame; covariances 0
/// (the simulation knows its state exactly).
nav_msgs::Odometry odometry(const ScenarioRun& run, const FrameNames& f, const ros::Time& t);
berm_sim::WheelStates wheelStates(const ScenarioRun& run, const WheelTrackers& tr, const ros::Time& t,
                                  const std::string& frame = "world");
berm_sim::SolverReport solverStats(const ScenarioRun& run, const ros::Time& t);
/// x, y, z, radius, speed as float32 (point_step 20), in `frame` (world).
sensor_msgs::PointCloud2 particleCloud(const World& world, const ros::Time& t, const std::string& frame = "world");
/// A DELETEALL marker (clears the previous run's markers in rviz) followed
/// by the berm's outline (cross sections at both ends, toe and crest edges)
/// and the C1 (green) and C2 (red) lines on the terrain, in `frame` (world).
visualization_msgs::MarkerArray bermMarkers(const BermGeometry& g, const CriteriaLines& lines, const ros::Time& t,
                                            const std::string& frame = "world");
berm_sim::RunResult runResultMsg(const ScenarioResult& r);
/// A rendered frame as sensor_msgs/Image (rgb8) and its pinhole
/// CameraInfo, in the camera's optical frame (z forward, x right, y down).
void cameraMessages(const Image& img, const Camera& cam, const ros::Time& t, sensor_msgs::Image& im,
                    sensor_msgs::CameraInfo& info, const std::string& optical_frame = "render_camera_optical");
/// world -> render_camera (x along the view, y left, z up) for the camera's
/// pose, and render_camera -> render_camera_optical (the fixed REP 103 turn).
std::vector<geometry_msgs::TransformStamped> cameraTransforms(const Camera& cam, const FrameNames& f,
                                                              const ros::Time& t);

/// <dir>/<scenario>_<berm>_H<h>_<v>kmh.bag
std::string defaultBagName(const std::string& dir, const std::string& scenario, const std::string& berm, double height, double speed_kmh);
/// The bag after the n-th ~reset: "<stem>_reset<n>.bag".
std::string resetBagName(const std::string& bag, int n);
/// True when `topic` is to be recorded: `list` empty (everything), or it
/// holds the topic's full name or its last component ("wheel_states").
bool recordsTopic(const std::vector<std::string>& list, const std::string& topic);

}  // namespace berm_sim
