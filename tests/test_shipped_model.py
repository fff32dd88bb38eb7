"""The model shipped in models/: its targets on committed real scans, on unseen synthetic worlds at
every mount, and (where ../shared has it) on the labelled SemanticKITTI scan."""

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

from cad_layer.ground import ground_transform
from cad_layer.model import SHIPPED_MODEL, CADModel
from cad_train.data.kitti import resample_directions
from cad_train.evaluation.real import read_scan
from cad_train.sim.generate import SequenceConfig, frame_stream

SHIPPED = SHIPPED_MODEL
REAL = Path(__file__).parent / "data" / "real"
KITTI = Path(__file__).parents[1] / ".." / "shared" / "data" / "semantickitti_sample" / "000000.bin"
OPEN_STREETS = ["ouster_os1_128_street", "ouster_os1_32", "velodyne_vls128"]


@pytest.fixture(scope="module")
def model():
    return CADModel.load(SHIPPED)


def test_shipped_model_works_in_the_ground_frame(model):
    assert model.meta["input_frame"] == "ground" and model.meta["use_intensity"] is False
    assert model.num_frames == 5 and model.meta["preset"] == "cpu-v2"


@pytest.mark.parametrize("street", OPEN_STREETS)
def test_shipped_model_leaves_an_open_real_street_open(model, street):
    """The issue's target: at most 10% of the directions blocked within 2 m (a robot can move)."""
    scan = read_scan(sorted((REAL / street).glob("*.bin"))[-1], model.num_frames - 1)
    depths, _ = model.infer(scan.frames, scan.poses, model_frame=scan.model_frame)
    assert (depths < 2.0).mean() <= 0.10


def synthetic_accuracy(model, sensor, height, tilt=(0.0, 0.0), scenario="street", seed=999, frames=7):
    config = SequenceConfig(scenario=scenario, seed=seed, frames=frames, sensor=sensor, vehicle="ugv",
                            sensor_height=height, mount_tilt_deg=tilt)  # fmt: skip
    mount = ground_transform(**config.mount())
    history, poses, errors = [], [], []
    for k, _, pose, scan, depths, _ in frame_stream(config):
        history.insert(0, scan.points)
        poses.insert(0, pose)
        if k >= model.num_frames - 1:
            n = model.num_frames
            predicted, confidence = model.infer(history[:n], poses[:n], model_frame=mount)
            assert ((confidence > 0) & (confidence <= 1)).all()
            errors.append(np.abs(predicted - resample_directions(depths, model.grid.num_directions)[0]))
    return float((np.concatenate(errors) <= 0.5).mean())


@pytest.mark.parametrize("height, tilt", [(0.3, (0, 0)), (0.8, (0, 0)), (1.5, (0, 0)), (2.2, (0, 0)),
                                          (1.2, (0, 5.0)), (1.2, (-5.0, 0))])  # fmt: skip
def test_shipped_model_is_invariant_to_the_mount(model, height, tilt):
    """One unseen street seen by an OS1-64 from 0.3 to 2.2 m and tilted by 5 degrees."""
    assert synthetic_accuracy(model, "os1-64", height, tilt) >= MOUNT_ACCURACY


@pytest.mark.skipif(not KITTI.exists(), reason="../shared/data/semantickitti_sample is not here")
def test_shipped_model_on_the_labelled_real_kitti_scan(model):
    scan = read_scan(KITTI, 0, sensor_height=1.73)
    depths, _ = model.infer(scan.frames, scan.poses, model_frame=scan.model_frame)
    truth, _ = resample_directions(scan.labels, model.grid.num_directions)
    assert (np.abs(depths - np.minimum(truth, 15.0)) <= 0.5).mean() >= KITTI_ACCURACY


@pytest.mark.ros
def test_demo_plays_a_bag_through_the_node_and_leaves_no_process_behind(tmp_path):
    from cad_train.demo import run

    row = run(tmp_path, frames=8, seed=3, model_path=SHIPPED, rate=0.5)
    report = (tmp_path / "report.md").read_text()
    assert "| cad_costmap_node |" in report and "| height-band |" in report
    assert 0 <= row["total_accuracy"] <= 1 and row["frames"] >= 1
    # every cloud, but the first may race the subscriber's connection to rosbag play on a busy machine
    assert int(row["node"]["received"]) >= 7
    assert (tmp_path / "frame.png").read_bytes()[:4] == b"\x89PNG"
    children = subprocess.run(["pgrep", "-P", str(os.getpid())], capture_output=True, text=True).stdout.split()
    assert children == []
