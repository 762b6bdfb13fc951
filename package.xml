<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>berm_sim</name>
  <version>0.1.0</version>
  <description>
    Predicts whether a waste-rock safety berm stops a loaded CAT 797F haul truck
    (629 t): non-smooth DEM for the rock plus multibody dynamics for the truck,
    stepped with the SPOOK integrator.
  </description>
  <maintainer email="maintainers@users.noreply.bermsim.example">Bermsim maintainers</maintainer>
  <license>TODO</license>

  <buildtool_depend>catkin</buildtool_depend>

  <!-- physics core (header-only Eigen) -->
  <build_depend>eigen</build_depend>
  <build_export_depend>eigen</build_export_depend>

  <!-- assets: meshes and configuration files -->
  <depend>assimp</depend>
  <depend>yaml-cpp</depend>
  <depend>urdfdom</depend>

  <!-- ROS layer -->
  <depend>roscpp</depend>
  <depend>rosbag</depend>
  <depend>tf2_ros</depend>
  <depend>tf2_eigen</depend>
  <depend>urdf</depend>
  <depend>std_msgs</depend>
  <depend>std_srvs</depend>
  <depend>tf2_msgs</depend>
  <depend>rosgraph_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>image_transport</depend>
  <depend>nav_msgs</depend>
  <depend>diagnostic_msgs</depend>
  <depend>diagnostic_updater</depend>
  <depend>actionlib</depend>
  <depend>actionlib_msgs</depend>
  <exec_depend>robot_state_publisher</exec_depend>

  <!-- msg/ and srv/ -->
  <build_depend>message_generation</build_depend>
  <build_export_depend>message_runtime</build_export_depend>
  <exec_depend>message_runtime</exec_depend>

  <test_depend>gtest</test_depend>
  <test_depend>rostest</test_depend>
</package>
