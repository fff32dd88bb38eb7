<?xml version="1.0"?>
<!-- A simulated robot to drive with the obstacle layer: a cad-nav scenario (cad-sim live) publishes
     its LiDAR, tf and /clock; cad_costmap_node turns the clouds into cad/grid; a route planner
     follows the scenario's route on that grid and drives the robot by cmd_vel. The run's outcome
     (success, collision with what, stuck, timeout) comes as JSON on /outcome.
     roslaunch cad_layer nav_sandbox.launch scenario:=sidewalk mode:=dynamic seed:=3 [rviz:=true]
     Replace the planner with your own: it gets cad/grid (or cad/scan), tf and /route, and sends cmd_vel. -->
<launch>
  <arg name="scenario" default="driveway" doc="driveway, sidewalk, corridor or stairhall"/>
  <arg name="mode" default="static" doc="static or dynamic (pedestrians)"/>
  <arg name="seed" default="0" doc="the run's seed, as in cad-nav table"/>
  <arg name="model_path" default="" doc="exported model; empty: the shipped one"/>
  <arg name="planner" default="true" doc="start the sandbox route planner (false: bring your own)"/>
  <arg name="rviz" default="false" doc="also start RViz with config/cad_layer.rviz (needs the rviz package)"/>

  <param name="use_sim_time" value="true"/>
  <!-- required: the launch ends with the run. -->
  <node pkg="cad_layer" type="cad_sim_world" name="cad_sim_world" output="screen" required="true">
    <param name="scenario" value="$(arg scenario)"/>
    <param name="mode" value="$(arg mode)"/>
    <param name="seed" value="$(arg seed)"/>
    <!-- s of wall time to wait for the obstacle layer and a planner before the clock starts -->
    <param name="wait" value="90"/>
  </node>
  <include file="$(find cad_layer)/launch/cad_costmap.launch">
    <arg name="model_path" value="$(arg model_path)"/>
    <arg name="base_frame" value="base_footprint"/>
  </include>
  <node if="$(arg planner)" pkg="cad_layer" type="cad_route_planner" name="cad_route_planner" output="screen"/>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find cad_layer)/config/cad_layer.rviz"/>
</launch>
