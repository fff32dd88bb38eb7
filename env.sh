# Source this file (". ./env.sh") to use the project: the venv first on PATH, and this folder on
# ROS_PACKAGE_PATH so that `rospack find cad_layer`, rosrun and roslaunch find the package.
CAD_LAYER_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]:-$0}")" && pwd)"
export CAD_LAYER_ROOT
case ":${ROS_PACKAGE_PATH:-}:" in
  *":$CAD_LAYER_ROOT:"*) ;;
  *) export ROS_PACKAGE_PATH="$CAD_LAYER_ROOT${ROS_PACKAGE_PATH:+:$ROS_PACKAGE_PATH}" ;;
esac
case ":$PATH:" in
  *":$CAD_LAYER_ROOT/build/venv/bin:"*) ;;
  *) export PATH="$CAD_LAYER_ROOT/build/venv/bin:$PATH" ;;
esac
