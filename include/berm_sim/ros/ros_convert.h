// Conversions from a ScenarioRun to ROS messages (berm_sim_node): tf frames,
// joint states, wheel states, the particle cloud, berm markers, the result.
//
// Frames (REP 103/105): `world` (fixed, the berm frame of scenario.h: x
// toward and across the berm, y along it, z up) -> `odom` (static identity)
// -> `base_link` (the truck, at the URDF root link `chassis`'s frame) ->
// `chassis` (static identity) -> every other URDF link by its parent link.
#pragma once

#include <geometry_msgs/TransformStamped.h>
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

/// The static frames: world -> odom and base_link -> chassis, identities.
std::vector<geometry_msgs::TransformStamped> staticTransforms(const ros::Time& t);
/// odom -> base_link and every URDF link from its parent link.
std::vector<geometry_msgs::TransformStamped> linkTransforms(const ScenarioRun& run, const ros::Time& t);
/// The URDF's moving joints (revolute, continuous, prismatic) at their
/// positions relative to the zero configuration (rad or m), velocities 0.
sensor_msgs::JointState jointState(const ScenarioRun& run, const ros::Time& t);
berm_sim::WheelStates wheelStates(const ScenarioRun& run, const WheelTrackers& tr, const ros::Time& t);
berm_sim::SolverReport solverStats(const ScenarioRun& run, const ros::Time& t);
/// x, y, z, radius, speed as float32 (point_step 20), frame world.
sensor_msgs::PointCloud2 particleCloud(const World& world, const ros::Time& t);
/// The berm's outline (cross sections at both ends, toe and crest edges)
/// and the C1 (green) and C2 (red) lines on the terrain, frame world.
visualization_msgs::MarkerArray bermMarkers(const BermGeometry& g, const CriteriaLines& lines, const ros::Time& t);
berm_sim::RunResult runResultMsg(const ScenarioResult& r);
/// A rendered frame as sensor_msgs/Image (rgb8) and its pinhole
/// CameraInfo (frame render_camera: z forward, x right, y down).
void cameraMessages(const Image& img, const Camera& cam, const ros::Time& t, sensor_msgs::Image& im,
                    sensor_msgs::CameraInfo& info);
/// world -> render_camera for the camera's pose.
geometry_msgs::TransformStamped cameraTransform(const Camera& cam, const ros::Time& t);

/// <dir>/<scenario>_<berm>_H<h>_<v>kmh.bag
std::string defaultBagName(const std::string& dir, const std::string& scenario, const std::string& berm, double height, double speed_kmh);
/// The bag after the n-th ~reset: "<stem>_reset<n>.bag".
std::string resetBagName(const std::string& bag, int n);
/// True when `topic` is to be recorded: `list` empty (everything), or it
/// holds the topic's full name or its last component ("wheel_states").
bool recordsTopic(const std::vector<std::string>& list, const std::string& topic);

}  // namespace berm_sim
