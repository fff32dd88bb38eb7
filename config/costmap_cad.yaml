# costmap_2d ObstacleLayer fed by the CAD obstacle layer's cad/scan (one ray per CAD direction).
# Load it into move_base's costmap namespaces, e.g. in a launch file:
#   <rosparam file="$(find cad_layer)/config/costmap_cad.yaml" command="load" ns="local_costmap"/>
#   <rosparam file="$(find cad_layer)/config/costmap_cad.yaml" command="load" ns="global_costmap"/>
# and remap the topic if cad_costmap_node runs in another namespace.
plugins:
  - {name: cad_obstacles, type: "costmap_2d::ObstacleLayer"}
  - {name: inflation, type: "costmap_2d::InflationLayer"}

cad_obstacles:
  enabled: true
  observation_sources: cad_scan
  combination_method: 1           # maximum with the layers below
  cad_scan:
    topic: cad/scan
    data_type: LaserScan
    marking: true                 # a border marks an obstacle ...
    clearing: true                # ... and the ray up to it is cleared
    inf_is_valid: true            # +inf (free to R, REP 117) clears the whole ray; needs use_inf: true
    obstacle_range: 14.5          # a little below R = 15 m: a border at R means "free to R"
    raytrace_range: 15.0          # >= R
    min_obstacle_height: 0.0      # the scan points sit at the sensor's height in the global frame
    max_obstacle_height: 2.5
    expected_update_rate: 0.5     # s; cad/scan comes at the LiDAR rate unless inference is slower
    observation_persistence: 0.0

inflation:
  inflation_radius: 0.5
  cost_scaling_factor: 5.0
