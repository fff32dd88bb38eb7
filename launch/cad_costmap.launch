<?xml version="1.0"?>
<!-- The CAD obstacle layer: LiDAR point clouds + tf in; CAD rays out as LaserScan (cad/scan),
     OccupancyGrid (cad/grid) and a border Marker (cad/border); latency and health on /diagnostics.
     roslaunch cad_layer cad_costmap.launch cloud_in:=/velodyne_points
     Feed cad/scan to costmap_2d's ObstacleLayer with config/costmap_cad.yaml. -->
<launch>
  <arg name="cloud_in" default="points" doc="sensor_msgs/PointCloud2 topic of the LiDAR"/>
  <arg name="model_path" default="" doc="exported model (.pt); empty: the shipped models/cad_cpu_sim.pt"/>
  <arg name="device" default="cpu" doc="cpu or cuda"/>
  <arg name="odom_frame" default="odom" doc="fixed frame that places the history clouds (REP 105)"/>
  <arg name="base_frame" default="base_link" doc="frame of cad/grid; empty: the cloud's frame"/>
  <arg name="ground_frame" default="base_footprint" doc="frame on the ground below the robot (REP 120)"/>
  <arg name="sensor_height" default="0.0" doc="m of the LiDAR above the ground when tf lacks ground_frame; 0: none"/>

  <node pkg="cad_layer" type="cad_costmap_node" name="cad_costmap_node" output="screen">
    <remap from="points" to="$(arg cloud_in)"/>

    <!-- Exported model (cad-train export); it carries its grid and history length, and a
         file that does not match this runtime refuses to load with the reason. -->
    <param name="model_path" value="$(arg model_path)"/>
    <!-- cpu or cuda. -->
    <param name="device" value="$(arg device)"/>
    <!-- Inference backend of models on pillar statistics: auto times TorchScript, ONNX Runtime and
         OpenVINO (those installed) at start and keeps the fastest; or name one. -->
    <param name="backend" value="auto"/>
    <!-- Inference threads; 0: half the cores this process may use, at least 1, at most 4 (the node
         shares the CPU: a pool as wide as the machine stalls when another process holds a core). -->
    <param name="threads" value="0"/>
    <!-- History clouds fused with the current one; -1: as many as the model was trained with (f).
         Fewer is allowed (less latency, less memory of occluded things); more is refused. -->
    <param name="num_history" value="-1"/>
    <!-- Fixed frame: each cloud's pose is odom_frame <- cloud frame at the cloud's stamp. Clouds that
         cannot be placed are used alone (single frame) with a throttled warning. -->
    <param name="odom_frame" value="$(arg odom_frame)"/>
    <!-- Frame of cad/grid, a rolling window centred on it; empty or unknown: the cloud's frame.
         cad/scan and cad/border are always in the cloud's frame, where the rays start. -->
    <param name="base_frame" value="$(arg base_frame)"/>
    <!-- The model works in the ground frame below the LiDAR: tf ground_frame <- cloud frame gives the
         LiDAR's height and its roll and pitch (read once per cloud frame; a time jump reads it again). -->
    <param name="ground_frame" value="$(arg ground_frame)"/>
    <!-- Fallback when that transform is missing: the LiDAR's height above the ground (m, level mount).
         0 with no transform: clouds are dropped with an error naming both. -->
    <param name="sensor_height" value="$(arg sensor_height)"/>
    <!-- The robot's own body around the LiDAR: front, back, left, right in metres (x forward, y left);
         returns below the sensor inside it are cropped before the model (drivers that do not crop
         the vehicle send them, and in one frame they look like an obstacle). Empty: nothing cropped. -->
    <rosparam param="ego_box">[]</rosparam>
    <!-- Accept clouds only in this frame (empty: any named frame). -->
    <param name="sensor_frame" value=""/>
    <!-- Seconds to wait for tf at a cloud's stamp before falling back. -->
    <param name="transform_tolerance" value="0.1"/>
    <!-- Odom moving faster than this (m/s) or turning faster (rad/s) between two clouds is a jump
         (a reset, a relocalisation), not motion: the history is cleared instead of fused. -->
    <param name="max_speed" value="20.0"/>
    <param name="max_yaw_rate" value="3.0"/>
    <!-- REP 117: directions free out to R are +inf (true) or range_max (false). costmap_2d clears
         along +inf rays only with inf_is_valid: true. -->
    <param name="use_inf" value="true"/>
    <!-- Directions whose confidence (max probability) is below this are published unknown: NaN in
         cad/scan (costmap_2d ignores them), -1 along the ray in cad/grid. 0 keeps every direction. -->
    <param name="min_confidence" value="0.0"/>
    <!-- cad/grid: side of the square window (m) and cell size (m). -->
    <param name="grid_size" value="30.0"/>
    <param name="grid_resolution" value="0.1"/>
    <!-- Publish cad/grid (OccupancyGrid) and cad/border (Marker for RViz); cad/scan is always on. -->
    <param name="publish_grid" value="true"/>
    <param name="publish_border" value="true"/>
    <!-- Seconds without a cloud before the node says the input stopped (it publishes only on clouds,
         so nothing stale goes out; /diagnostics turns STALE). -->
    <param name="input_timeout" value="1.0"/>
    <!-- Seconds between /diagnostics summaries (latency median and p95, drops, fallbacks). -->
    <param name="diagnostics_period" value="1.0"/>
  </node>
</launch>
