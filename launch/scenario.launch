<launch>
  <!-- One scenario run in berm_sim_node (README.md "ROS node").
       roslaunch berm_sim scenario.launch scenario:=S2 berm:=tri height:=2 speed_kmh:=30
       roslaunch's arg listing (the ros-args option) puts an arg whose default is empty (berm_file, bag) under
       "Required Arguments" (roslaunch's arg_dump treats "" as no default); both are optional.
       The run parameters' args (scenario ... threads) are the lines that `berm_sim help-params` prints
       with its option launch-args from the table of include/berm_sim/study/run_parameters.h (the test
       docs.run_parameters checks them). -->
  <arg name="scenario" default="S2" doc="the scenario: S1 reversing, S2 head-on, S3 shallow angle, S4 skidding; one of S1, S2, S3 or S4"/>
  <arg name="berm" default="tri" doc="berm geometry (model.md Table 8); one of tri, tra1 or tra2"/>
  <arg name="height" default="2" doc="berm height H, in (0, 10] m"/>
  <arg name="top_width" default="-1" doc="berm top width B, in [0, 20] m; negative: the geometry's, 0, 1, 2 m for tri, tra1, tra2"/>
  <arg name="length" default="0" doc="berm length, in [5, 200] m; 0: the scenario's, 30 m for S1/S2, 60 m for S3/S4"/>
  <arg name="berm_file" default="" doc="optional, empty by default: a saved berm (a regular file) to use instead of generating one; its geometry and PSD scale, so its resolution, win; empty: none (the berm is generated)"/>
  <arg name="speed_kmh" default="30" doc="approach speed, in (0, 200] km/h"/>
  <arg name="angle_deg" default="-1" doc="approach angle beta between the berm's axis and the travel, in [0, 90] deg; negative: the scenario's, 90 for S1/S2, 30 for S3, 0 for S4"/>
  <arg name="resolution" default="coarse" doc="the berm's PSD: the study's scaled by 2 for coarse (1/8 of the particles, quick), 1.4 for medium (about 1/3), 1 for full; one of coarse, medium or full"/>
  <arg name="load" default="loaded" doc="the truck's load; one of loaded or empty"/>
  <arg name="max_time" default="20" doc="simulated time limit after the release, in (0, 600] s"/>
  <arg name="threads" default="1" doc="solver threads, an integer in [1, 256]"/>
  <arg name="real_time" default="false" doc="throttle the simulation to real time (for viewing)"/>
  <arg name="autostart" default="true" doc="start stepping at once (false: paused, see ~unpause, ~step)"/>
  <arg name="exit_when_done" default="false" doc="shut the node (and with it this launch) down when the run ends"/>
  <arg name="output_rate" default="100" doc="rate of /tf, /joint_states, ~wheel_states, ~solver_stats [Hz of sim time]"/>
  <arg name="particles_rate" default="5" doc="rate of ~particles [Hz of sim time], published only while subscribed"/>
  <arg name="record" default="false" doc="record a bag in the node (LZ4)"/>
  <arg name="out_dir" default="$(optenv PWD /tmp)/runs" doc="output folder (bags); default runs/ in the folder roslaunch was started from"/>
  <arg name="bag" default="" doc="optional, empty by default: the bag file; empty: OUT_DIR/SCENARIO_BERM_HH_VKMH.bag"/>
  <arg name="record_particle_decimation" default="10" doc="record every N-th particle cloud"/>
  <arg name="render" default="false" doc="render frames (OUT_DIR/SCENARIO_N_frames/) and publish ~camera/image"/>
  <arg name="camera" default="oblique" doc="render camera: side, oblique, top, behind, follow"/>
  <arg name="render_fps" default="10" doc="rendered frames per simulated second"/>
  <arg name="rviz" default="false" doc="open rviz with config/berm_sim.rviz (in the node's namespace)"/>
  <arg name="headless" default="$(eval optenv('DISPLAY', '') == '')"
       doc="no GUI at all, even with rviz:=true (default: true only when there is no DISPLAY)"/>
  <arg name="node_name" default="berm_sim_node" doc="the node's name (rviz follows it)"/>
  <arg name="world_frame" default="world" doc="the fixed frame (REP 105 world; rviz's fixed frame)"/>
  <arg name="odom_frame" default="odom" doc="the odometry frame (identity to world)"/>
  <arg name="base_frame" default="base_link" doc="~odom's child frame: a link of the URDF"/>
  <arg name="params" default="$(find berm_sim)/config/berm_sim_node.yaml"
       doc="node parameters without a launch arg (solver step h, iterations, seed, render size, record_topics)"/>

  <param name="use_sim_time" value="true"/>
  <param name="robot_description" textfile="$(find berm_sim)/urdf/cat797f.urdf"/>

  <!-- Not marked required (a required node's clean exit prints the red "REQUIRED process has
       died!" banner): with exit_when_done the node exits 0 after its run and then asks its
       roslaunch to shut down (SIGINT, as Ctrl-C), which also stops a master roslaunch started;
       a crash still shows as "process has died". -->
  <node name="$(arg node_name)" pkg="berm_sim" type="berm_sim_node" output="screen">
    <rosparam command="load" file="$(arg params)"/>
    <param name="scenario" value="$(arg scenario)"/>
    <param name="berm" value="$(arg berm)"/>
    <param name="height" value="$(arg height)" type="double"/>
    <param name="top_width" value="$(arg top_width)" type="double"/>
    <param name="length" value="$(arg length)" type="double"/>
    <param name="berm_file" value="$(arg berm_file)"/>
    <param name="speed_kmh" value="$(arg speed_kmh)" type="double"/>
    <param name="angle_deg" value="$(arg angle_deg)" type="double"/>
    <param name="resolution" value="$(arg resolution)"/>
    <param name="load" value="$(arg load)"/>
    <param name="max_time" value="$(arg max_time)" type="double"/>
    <param name="threads" value="$(arg threads)" type="int"/>
    <param name="real_time" value="$(arg real_time)"/>
    <param name="autostart" value="$(arg autostart)"/>
    <param name="exit_when_done" value="$(arg exit_when_done)"/>
    <param name="output_rate" value="$(arg output_rate)" type="double"/>
    <param name="particles_rate" value="$(arg particles_rate)" type="double"/>
    <param name="record" value="$(arg record)"/>
    <param name="bag" value="$(arg bag)"/>
    <param name="out_dir" value="$(arg out_dir)"/>
    <param name="record_particle_decimation" value="$(arg record_particle_decimation)" type="int"/>
    <param name="render" value="$(arg render)"/>
    <param name="camera" value="$(arg camera)"/>
    <param name="render_fps" value="$(arg render_fps)" type="double"/>
    <param name="world_frame" value="$(arg world_frame)"/>
    <param name="odom_frame" value="$(arg odom_frame)"/>
    <param name="base_frame" value="$(arg base_frame)"/>
  </node>

  <!-- rviz in the node's namespace: the config's relative topic names (particles, berm, camera/image)
       resolve to this node's, whatever its name. -->
  <node if="$(eval rviz and not headless)" ns="$(arg node_name)" name="rviz" pkg="rviz" type="rviz"
        args="-d $(find berm_sim)/config/berm_sim.rviz --fixed-frame $(arg world_frame)"/>
</launch>
