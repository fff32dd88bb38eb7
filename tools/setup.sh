#!/usr/bin/env bash
# One-command setup on Debian 12 (bookworm) or 13 (trixie); safe to re-run.
#   1. Debian packages: ROS 1 (ros_comm), PCL, Eigen, a C++ toolchain, chromium for the label app's
#      test  (skipped when present)
#   2. build/venv from /usr/bin/python3 with system site packages, so rospy and torch live together
#   3. the Python packages at the versions of requirements/lock.txt (torch 2.13.0's CPU build, the build
#      tools, every extra and the test tools), then this project (editable, with its native module)
set -euo pipefail
cd "$(dirname "$0")/.."

VENV=build/venv
APT_PACKAGES=(
  ros-core rosbash python3-rospy python3-rosbag python3-tf2-ros python3-sensor-msgs python3-nav-msgs
  python3-geometry-msgs python3-visualization-msgs python3-diagnostic-msgs python3-roslaunch python3-rostest
  libsensor-msgs-dev libnav-msgs-dev libpcl-dev libeigen3-dev
  python3-venv python3-dev cmake make g++ git
  chromium chromium-driver  # cad-label's browser test (tests/test_label_browser.py)
  clang libclang-rt-dev  # libFuzzer for the native code's fuzz harnesses (tools/fuzz.sh)
)

say() { printf '\033[1m[setup]\033[0m %s\n' "$*"; }

install_debian_packages() {
  local missing=()
  for pkg in "${APT_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
  done
  [ ${#missing[@]} -eq 0 ] && { say "Debian packages: all present"; return; }
  say "Debian packages to install: ${missing[*]}"
  local sudo=""
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null || { echo "setup: need root (or sudo) to apt-get install ${missing[*]}" >&2; exit 1; }
    sudo=sudo
  fi
  $sudo apt-get update -q
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
}

make_venv() {
  if [ ! -x "$VENV/bin/python" ] || ! "$VENV/bin/python" -c "import rospy" 2>/dev/null; then
    say "creating $VENV from /usr/bin/python3 (system site packages: rospy, rosbag, tf2)"
    rm -rf "$VENV"
    /usr/bin/python3 -m venv --system-site-packages "$VENV"
  fi
}

install_python_packages() {
  local py="$VENV/bin/python" version
  version=$("$py" -c 'import sys; print(f"{sys.version_info.major}.{sys.version_info.minor}")')
  if [ "$version" != "3.11" ]; then
    say "NOTE: Debian's python3 is $version here; the lock was resolved for 3.11 and may not install."
  fi
  # Exact versions from the lock (tools/lock.sh writes it), so a new machine gets what CI tested.
  # The stamp holds the lock's hash, so a re-run skips pip unless the lock changed.
  local stamp="$VENV/.cad-deps" want
  want="$(sha256sum requirements/lock.txt | cut -d' ' -f1) python$version"
  if [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
    say "installing the locked Python packages (requirements/lock.txt) into $VENV"
    "$py" -m pip install -q -c requirements/lock.txt pip
    "$py" -m pip install -q -r requirements/lock.txt
    # ROS 1's Python packages are Debian's: PyPI's rospkg finds no Debian ROS package (tools/lock.py)
    for pkg in rospkg catkin-pkg; do
      if "$py" -m pip show -f "$pkg" 2>/dev/null | grep -q "^Location: $(pwd)/$VENV"; then
        "$py" -m pip uninstall -y -q "$pkg"
      fi
    done
    echo "$want" > "$stamp"
  fi
  say "building the native module (incremental)"
  "$py" -m pip install -q --no-build-isolation --no-deps -e .
}

install_debian_packages
make_venv
install_python_packages
say "done. Use it with:  . ./env.sh   (venv on PATH, ROS_PACKAGE_PATH for rospack/rosrun/roslaunch)"
