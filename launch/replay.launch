<launch>
  <!-- Plays a bag recorded by berm_sim_node (record:=true) with /clock, so an
       impact can be reviewed without simulating (README.md "ROS node").
       roslaunch berm_sim replay.launch bag:=/path/run.bag [rate:=0.5] [rviz:=true] -->
  <arg name="bag" doc="the bag file to play (absolute path)"/>
  <arg name="rate" default="1.0" doc="playback rate (1: real time)"/>
  <arg name="loop" default="false" doc="play the bag again and again"/>
  <arg name="rviz" default="false" doc="start rviz with config/berm_sim.rviz"/>
  <arg name="robot_state_publisher" default="false"
       doc="take the links from robot_state_publisher on the recorded /joint_states instead of the bag's /tf
            (the bag's /tf is then played on tf_bag and only its odom -> chassis transform is passed on)"/>
  <arg name="odom_frame" default="odom" doc="the recording's odom frame"/>
  <arg name="node_name" default="berm_sim_node" doc="the recording node's name (rviz's topics)"/>

  <param name="use_sim_time" value="true"/>
  <param name="robot_description" textfile="$(find berm_sim)/urdf/cat797f.urdf"/>
  <!-- One source per frame: either the bag's /tf (default) or robot_state_publisher plus the
       truck's root transform from the bag, never both. -->
  <node if="$(arg loop)" name="player" pkg="rosbag" type="play" output="screen" required="true"
        args="--clock --loop --rate $(arg rate) $(arg bag)">
    <remap if="$(arg robot_state_publisher)" from="/tf" to="tf_bag"/>
  </node>
  <node unless="$(arg loop)" name="player" pkg="rosbag" type="play" output="screen" required="true"
        args="--clock --rate $(arg rate) $(arg bag)">
    <remap if="$(arg robot_state_publisher)" from="/tf" to="tf_bag"/>
  </node>
  <group if="$(arg robot_state_publisher)">
    <node name="tf_root_relay" pkg="berm_sim" type="tf_root_relay">
      <param name="input" value="/tf_bag"/>
      <param name="parent" value="$(arg odom_frame)"/>
    </node>
    <node name="robot_state_publisher" pkg="robot_state_publisher" type="robot_state_publisher"/>
  </group>
  <node if="$(arg rviz)" ns="$(arg node_name)" name="rviz" pkg="rviz" type="rviz"
        args="-d $(find berm_sim)/config/berm_sim.rviz"/>
</launch>
