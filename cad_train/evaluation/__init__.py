"""cad-eval: score CAD models and the geometric baselines on KITTI-layout data and ROS 1 bags."""
