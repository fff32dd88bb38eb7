"""One scenario of the navigation table through a real roscore: the simulated robot (cad_sim_world),
the real cad_costmap_node and the sandbox route planner; it must end as the ROS-free loop does."""

import json
import os
import subprocess
from pathlib import Path

import pytest

from cad_train.common.ros_processes import node, package_env, roscore, wait_for
from cad_train.nav.loop import run
from cad_train.nav.perception import make_perception
from cad_train.nav.scenarios import build_scenario

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.ros


def test_the_sandbox_launch_runs_on_sim_time_with_the_grid_on_the_footprint():
    out = subprocess.run(
        ["roslaunch", "--dump-params", str(ROOT / "launch" / "nav_sandbox.launch"), "scenario:=sidewalk"],
        capture_output=True, text=True, check=True, env=package_env(os.environ),
    ).stdout  # fmt: skip
    assert "/use_sim_time: true" in out and "/cad_costmap_node/base_frame: base_footprint" in out
    assert "/cad_sim_world/scenario: sidewalk" in out


def _rosrun(env, log, *args):
    with open(log, "w") as out:
        return subprocess.Popen(["rosrun", "cad_layer", *args], env=env, stdout=out, stderr=subprocess.STDOUT,
                                start_new_session=True)  # fmt: skip


def test_a_driveway_run_through_roscore_and_the_node_ends_as_the_ros_free_loop(tmp_path):
    scenario = ("driveway", "static", 0)
    expected = run(build_scenario(*scenario), make_perception("cad-grid"))
    assert expected.outcome == "success", expected.summary()
    summary_file = tmp_path / "outcome.json"
    with roscore() as env:
        subprocess.run(["rosparam", "set", "/use_sim_time", "true"], env=env, check=True)
        with node(env, tmp_path / "node.log", {"base_frame": "base_footprint"}):
            planner = _rosrun(env, tmp_path / "planner.log", "cad_route_planner")
            world = _rosrun(env, tmp_path / "world.log", "cad_sim_world", "_scenario:=driveway", "_mode:=static",
                            "_seed:=0", "_wait:=60", f"_summary_file:={summary_file}")  # fmt: skip
            try:
                wait_for(lambda: world.poll() is not None, 240, "the simulated run to end")
            finally:
                for process in (world, planner):
                    if process.poll() is None:
                        os.killpg(process.pid, 2)
                    process.wait(timeout=20)
    assert world.returncode == 0, (tmp_path / "world.log").read_text()[-2000:]
    summary = json.loads(summary_file.read_text())
    assert summary["outcome"] == expected.outcome, (summary, (tmp_path / "planner.log").read_text()[-2000:])
    assert summary["time_s"] == pytest.approx(expected.time, abs=10.0)
