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
  <license file="LICENSE">BSD-3-Clause</license>

  <!-- Dependencies by rosdep key. Debian's ROS has no rosdep database:
       scripts/setup-deps installs the same things as Debian packages. -->
  <buildtool_depend>catkin</buildtool_depend>

  <!-- physics core: Eigen (header-only, in the installed headers); OpenMP
       comes with the compiler (libgomp) -->
  <build_depend>eigen</build_depend>
  <build_export_depend>eigen</build_export_depend>

  <!-- assets: URDF (urdfdom, TinyXML for package.xml), meshes, YAML config,
       the JSON berm_sim writes (yaml-cpp and nlohmann::json, header-only,
       are in the installed headers; Debian: nlohmann-json3-dev) -->
  <depend>liburdfdom-dev</depend>
  <depend>tinyxml</depend>
  <depend>assimp</depend>
  <depend>yaml-cpp</depend>
  <depend>nlohmann-json-dev</depend>

  <!-- render: off-screen OpenGL (OSMesa), PNG frames, text overlays;
       run.mp4 through the ffmpeg program. The overlay font is Debian's
       fonts-dejavu-core (DejaVuSans.ttf; it has no rosdep key). -->
  <depend>libosmesa6-dev</depend>
  <depend>libpng-dev</depend>
  <depend>freetype</depend>
  <exec_depend>ffmpeg</exec_depend>

  <!-- ROS layer: the node -->
  <depend>roscpp</depend>
  <depend>rosbag</depend>
  <depend>tf2_ros</depend>
  <depend>tf2_eigen</depend>
  <depend>tf2_msgs</depend>
  <depend>urdf</depend>
  <depend>std_msgs</depend>
  <depend>std_srvs</depend>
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

  <!-- launch/ (roslaunch; rosbag play, robot_state_publisher and rviz in
       replay.launch and scenario.launch), scripts/ (rospy: node_speed_sweep;
       matplotlib: design_charts, validation_charts) -->
  <exec_depend>roslaunch</exec_depend>
  <exec_depend>robot_state_publisher</exec_depend>
  <exec_depend>rviz</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>

  <!-- tests: gtest (unit tests), rostest (the node); the Slurm test uses
       Debian's slurm-wlm and munge when present and is skipped otherwise -->
  <test_depend>gtest</test_depend>
  <test_depend>rostest</test_depend>
</package>
