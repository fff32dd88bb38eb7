"""The ROS 1 side of the obstacle layer: parameters and the thin rospy node (convert, call, publish)."""
