"""The shipped launch files, costmap YAML and RViz config agree with the node they configure."""

import os
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import yaml

from cad_layer.ros.params import NodeParams
from cad_train.common.ros_processes import package_env, roscore
from cad_train.sim.generate import SequenceConfig, generate_sequence

ROOT = Path(__file__).resolve().parents[1]


def dump_params(*args) -> dict:
    env = package_env(os.environ)  # $(find cad_layer) in playback.launch
    out = subprocess.run(["roslaunch", "--dump-params", *args], capture_output=True, text=True, check=True, env=env)
    return yaml.safe_load(out.stdout)


@pytest.mark.ros
def test_the_launch_file_sets_every_node_parameter_with_the_nodes_defaults():
    params = {k.split("/")[-1]: v for k, v in dump_params(str(ROOT / "launch" / "cad_costmap.launch")).items()}
    assert params == NodeParams().model_dump()


def test_every_parameter_in_the_launch_file_is_documented_inline():
    node = ET.parse(ROOT / "launch" / "cad_costmap.launch").getroot().find("node")
    text = (ROOT / "launch" / "cad_costmap.launch").read_text()
    assert node.get("type") == "cad_costmap_node" and node.find("remap").get("from") == "points"
    for param in node.iter("param"):
        before = text[: text.index(f'<param name="{param.get("name")}"')].rstrip()
        documented = before.endswith("-->") or before.endswith("/>") and "<param" in before.splitlines()[-1]
        assert documented, f"{param.get('name')} has no comment above it"


@pytest.mark.ros
def test_playback_runs_on_sim_time_and_includes_the_node():
    params = dump_params(str(ROOT / "launch" / "playback.launch"), "bag:=run.bag")
    assert params["/use_sim_time"] is True and params["/cad_costmap_node/use_inf"] is True


@pytest.mark.ros
def test_playback_ends_cleanly_when_the_bag_has_played_and_leaves_no_sim_time(tmp_path):
    bag = tmp_path / "run.bag"
    generate_sequence(SequenceConfig(scenario="street", frames=6, seed=3, sequence="s"), tmp_path / "data", bag)
    with roscore() as env:  # a master the user started: what the launch sets stays unless removed
        launch = subprocess.run(
            ["roslaunch", str(ROOT / "launch" / "playback.launch"), f"bag:={bag}", "delay:=3", "rate:=2"],
            env=env, capture_output=True, text=True, timeout=180,
        )  # fmt: skip
        left = subprocess.run(["rosparam", "get", "/use_sim_time"], env=env, capture_output=True, text=True)
    output = launch.stdout + launch.stderr
    assert launch.returncode == 0, output[-3000:]
    assert "REQUIRED process" not in output and "the bag has played" in output, output[-3000:]
    assert "clouds published" in output  # the node stopped as on Ctrl-C and said how many it published
    assert left.returncode != 0, left.stdout  # /use_sim_time is gone


@pytest.mark.ros
def test_a_bag_that_cannot_be_played_still_ends_the_launch(tmp_path):
    bag = tmp_path / "not_a.bag"
    bag.write_text("not a bag")
    with roscore() as env:
        launch = subprocess.run(["roslaunch", str(ROOT / "launch" / "playback.launch"), f"bag:={bag}", "delay:=0"],
                                env=env, capture_output=True, text=True, timeout=120)  # fmt: skip
    output = launch.stdout + launch.stderr
    assert "cannot play" in output and "REQUIRED process [player" in output, output[-3000:]
    assert "Traceback" not in output, output[-3000:]


def test_the_costmap_yaml_observes_cad_scan_as_design_md_asks():
    config = yaml.safe_load((ROOT / "config" / "costmap_cad.yaml").read_text())
    layer = config["cad_obstacles"]
    source = layer[layer["observation_sources"]]
    assert source["topic"] == "cad/scan" and source["data_type"] == "LaserScan"
    assert source["marking"] and source["clearing"] and source["inf_is_valid"]
    radius = 15.0  # the shipped model's R
    assert source["raytrace_range"] >= radius > source["obstacle_range"] >= radius - 1.0
    assert {"name": "cad_obstacles", "type": "costmap_2d::ObstacleLayer"} in config["plugins"]


def test_the_rviz_config_shows_the_nodes_outputs():
    displays = yaml.safe_load((ROOT / "config" / "cad_layer.rviz").read_text())["Visualization Manager"]["Displays"]
    topics = {d.get("Topic") or d.get("Marker Topic") for d in displays}
    assert {"/cad/scan", "/cad/grid", "/cad/border", "/points"} <= topics
