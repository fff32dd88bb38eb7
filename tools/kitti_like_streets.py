"""Models on KITTI-like synthetic streets beside the real KITTI scan: is a miss on the real scan the
model's geometry or the scan's labels?

    build/venv/bin/python tools/kitti_like_streets.py MODEL [MODEL ...] [--kitti SCAN.bin]

(--kitti defaults to ../shared/data/semantickitti_sample/000000.bin; skipped where it is absent.)

Each model sees unseen cad-sim streets (seeds 901, 902) from an HDL-64E 1.73 m above the road on a
car, with and without the car's own body in the scan, and is scored on the last frame against the
world's exact borders; then the same on the labelled real scan, against its road-border labels.
Printed per case: the accuracy (within 0.5 m) and the share of directions whose border sits on the
inner edge of the ground returns (2.5-4.6 m, where the HDL-64E's lowest beam meets the road) while
the truth is beyond 6 m: a model that reads the blind zone as a drop does that.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from cad_layer.model import CADModel
from cad_train.data.kitti import resample_directions
from cad_train.data.metrics import CORRECT_WITHIN
from cad_train.evaluation.real import read_scan
from cad_train.sim.generate import SequenceConfig, frame_stream
from cad_train.sim.lidar import SensorEffects

KITTI = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "semantickitti_sample" / "000000.bin"
CAR_BODY = (2.3, 2.3, 0.9, 0.9, 0.6)  # front, back, left, right, top (m), as cad-sim's car bodies


def scores(predicted: np.ndarray, truth: np.ndarray) -> str:
    truth = np.minimum(truth, 15.0)
    ring = (predicted > 2.5) & (predicted < 4.6) & (truth > 6.0)
    accuracy = (np.abs(predicted - truth) <= CORRECT_WITHIN).mean()
    return f"accuracy {accuracy:6.1%}   border on the blind-zone edge {ring.mean():5.1%}"


def synthetic(model: CADModel, seed: int, body: tuple | None) -> str:
    config = SequenceConfig(scenario="street", seed=seed, frames=model.num_frames + 1, sensor="hdl64", vehicle="car",
                            sensor_height=1.73, effects=SensorEffects(ego_body=body),
                            params={"clear_ego_track": True, "ego_on": "road", "ego_speed": 5.0})  # fmt: skip
    mount = config.mount()
    history, poses, depths = [], [], None
    for _, _, pose, scan, depths, _ in frame_stream(config):  # noqa: B007 (the last frame's depths are scored)
        history.insert(0, scan.points)
        poses.insert(0, pose)
    n = model.num_frames
    predicted, _ = model.infer(history[:n], poses[:n], mount)
    return scores(predicted, resample_directions(depths, model.grid.num_directions)[0])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("models", nargs="+", type=Path)
    parser.add_argument("--kitti", type=Path, default=KITTI)
    args = parser.parse_args()
    for path in args.models:
        model = CADModel.load(path)
        print(f"{path.name} ({model.grid.num_radial} x {model.grid.num_directions})")
        for body in (None, CAR_BODY):
            for seed in (901, 902):
                case = "car body" if body else "no body "
                print(f"  synthetic street {seed}, {case}: {synthetic(model, seed, body)}")
        if args.kitti.is_file():
            scan = read_scan(args.kitti, 0, sensor_height=1.73)
            predicted, _ = model.infer(scan.frames, scan.poses, scan.mount)
            truth, _ = resample_directions(scan.labels, model.grid.num_directions)
            print(f"  real SemanticKITTI scan:              {scores(predicted, truth)}")


if __name__ == "__main__":
    main()
