"""Training data: KITTI-style sequences (cad-sim, SemanticKITTI), ROS 1 bags, pillarized samples."""
