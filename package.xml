<?xml version="1.0"?>
<package format="2">
  <name>cad_layer</name>
  <!-- The project's one version: pyproject.toml and CMake read it from here. -->
  <version>0.1.0</version>
  <description>
    LiDAR traversability for ground robots with Circular Accessible Depth (CAD): a learned obstacle
    layer that publishes LaserScan and OccupancyGrid for move_base-style planners.
  </description>
  <maintainer email="maintainers@cad-layer.invalid">CAD obstacle layer maintainers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>cmake</buildtool_depend>
  <build_depend>libpcl-all-dev</build_depend>
  <build_depend>eigen</build_depend>
  <build_depend>pybind11-dev</build_depend>

  <exec_depend>rospy</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <export>
    <build_type>cmake</build_type>
  </export>
</package>
