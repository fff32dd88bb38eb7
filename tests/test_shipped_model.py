"""The model shipped in models/ loads with this runtime and finds borders in an unseen world."""

import numpy as np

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


def test_demo_writes_a_report_and_a_picture(tmp_path):
    from cad_train.demo import run

    scores = run(tmp_path, frames=6, seed=3, model_path=SHIPPED)
    report = (tmp_path / "report.md").read_text()
    assert "| total | 1152 |" in report and 0 <= scores["total_accuracy"] <= 1
    assert (tmp_path / "frame.png").read_bytes()[:4] == b"\x89PNG"
