<launch>
  <!-- Plays a bag recorded by berm_sim_node (record:=true) with /clock, so an
       impact can be reviewed without simulating (README.md "ROS node").
       roslaunch berm_sim replay.launch bag:=/path/run.bag [rate:=0.5] [rviz:=true] -->
  <arg name="bag" doc="the bag file to play (absolute path)"/>
  <arg name="rate" default="1.0" doc="playback rate (1: real time)"/>
  <arg name="loop" default="false" doc="play the bag again and again"/>
  <arg name="rviz" default="false" doc="start rviz with config/berm_sim.rviz"/>
  <arg name="robot_state_publisher" default="false"
       doc="also run robot_state_publisher on the recorded /joint_states (the bag's /tf already holds every link)"/>

  <param name="use_sim_time" value="true"/>
  <param name="robot_description" textfile="$(find berm_sim)/urdf/cat797f.urdf"/>
  <node if="$(arg loop)" name="player" pkg="rosbag" type="play" output="screen" required="true"
        args="--clock --loop --rate $(arg rate) $(arg bag)"/>
  <node unless="$(arg loop)" name="player" pkg="rosbag" type="play" output="screen" required="true"
        args="--clock --rate $(arg rate) $(arg bag)"/>
  <node if="$(arg robot_state_publisher)" name="robot_state_publisher" pkg="robot_state_publisher"
        type="robot_state_publisher"/>
  <node if="$(arg rviz)" name="rviz" pkg="rviz" type="rviz" args="-d $(find berm_sim)/config/berm_sim.rviz"/>
</launch>
