"""The model shipped in models/ loads with this runtime and finds borders in an unseen world."""

import os
import subprocess

import numpy as np
import pytest

from cad_layer.model import SHIPPED_MODEL, CADModel
from cad_train.data.kitti import resample_directions
from cad_train.sim.generate import SequenceConfig, frame_stream

SHIPPED = SHIPPED_MODEL


def test_shipped_model_loads_and_works_on_a_world_it_never_saw():
    model = CADModel.load(SHIPPED)
    assert model.num_frames == 5 and model.grid.num_directions == 192 and model.meta["preset"] == "cpu"
    frames, poses, errors = [], [], []
    for k, _, pose, scan, depths, _ in frame_stream(SequenceConfig(scenario="street", seed=999, frames=12)):
        frames.insert(0, scan.points)
        poses.insert(0, pose)
        if k >= 4:
            predicted, confidence = model.infer(frames[:5], poses[:5])
            truth, _ = resample_directions(depths, 192)
            errors.append(np.abs(predicted - truth))
            assert ((confidence > 0) & (confidence <= 1)).all()
    accuracy = (np.concatenate(errors) <= 0.5).mean()
    assert accuracy > 0.7, accuracy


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
