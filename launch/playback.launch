<?xml version="1.0"?>
<!-- Play a recorded bag through the obstacle layer on simulated time.
     roslaunch cad_layer playback.launch bag:=/path/to/run.bag [rate:=0.5] [rviz:=true] -->
<launch>
  <arg name="bag" doc="ROS 1 bag with a PointCloud2 topic and /tf (cad-sim generate --bag writes one)"/>
  <arg name="cloud_in" default="/points" doc="the bag's PointCloud2 topic"/>
  <arg name="rate" default="1.0" doc="playback speed factor"/>
  <arg name="model_path" default="" doc="exported model; empty: the shipped one"/>
  <arg name="delay" default="5" doc="s rosbag play sleeps after advertising each topic, while the node loads its model"/>
  <arg name="rviz" default="false" doc="also start RViz with config/cad_layer.rviz (needs the rviz package)"/>

  <param name="use_sim_time" value="true"/>
  <include file="$(find cad_layer)/launch/cad_costmap.launch">
    <arg name="cloud_in" value="$(arg cloud_in)"/>
    <arg name="model_path" value="$(arg model_path)"/>
  </include>
  <!-- The player ends the launch when the bag has played, as Ctrl-C does, and removes the
       /use_sim_time set above from the master (cad_layer/ros/playback.py). A bag it cannot play
       ends the launch too (required), with roslaunch's red REQUIRED line. -->
  <node pkg="cad_layer" type="cad_play_bag" name="player" required="true" output="screen"
        args="--end-launch --clock -d $(arg delay) -r $(arg rate) $(arg bag)"/>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find cad_layer)/config/cad_layer.rviz"/>
</launch>
