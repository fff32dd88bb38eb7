"""cad-nav: closed-loop navigation runs in cad-sim worlds (the paper's navigation table) and the ROS sandbox."""
