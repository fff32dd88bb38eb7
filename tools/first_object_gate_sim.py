"""The scorecard's SemanticKITTI gate, read on cad-sim frames: how often does a model's border pass
the first physical object of a direction, in a world where that is all a difference of data?

    build/venv/bin/python tools/first_object_gate_sim.py MODEL [MODEL ...] [--seeds 4] [--hedges 0.6]
        [--foliage-depth 1.2] [--foliage-gaps 0.4]

cad-sim labels its points with SemanticKITTI's classes, so `first_objects` (the gate's reading of
a labelled scan) runs on them unchanged. Each model sees one frame (history = the frame repeated,
as the gate's real frame) of unseen streets (seeds 100, 101, ...) from an HDL-64E 1.73 m above the
road on a car. Printed per model: directions beyond their first object out of those with one,
beside the same figure on the real frame where ../shared has it, and the accuracy against the
exact truth. A model far worse on the real frame than here meets something cad-sim does not draw,
or is unsure in a way this decode hides (docs/training.md, "Stop 38").
"""

from __future__ import annotations

import argparse

import numpy as np

from cad_layer import GridSpec
from cad_layer.model import CADModel
from cad_train.common.profiles import CAR
from cad_train.data.semantickitti import first_objects
from cad_train.methods.registry import make_method
from cad_train.reports.scorecard import KITTI, kitti_gates
from cad_train.sim.generate import SequenceConfig, frame_stream
from cad_train.sim.lidar import SensorEffects


def sim_gate(model: CADModel, seeds: int, params: dict, effects: SensorEffects) -> tuple[int, int, float]:
    """(directions beyond their first object, directions with one, accuracy within 0.5 m)."""
    beyond, total, accuracy = 0, 0, []
    for seed in range(100, 100 + seeds):
        config = SequenceConfig(scenario="street", seed=seed, frames=1, sensor="hdl64", vehicle="car",
                                sensor_height=1.73, params={"ego_on": "road", "clear_ego_track": True, **params},
                                effects=effects)  # fmt: skip
        ((_, _, pose, scan, depths, _),) = list(frame_stream(config))
        predicted, _ = model.infer([scan.points] * model.num_frames, [pose] * model.num_frames, config.mount())
        grid = GridSpec(radius=model.grid.radius, num_radial=8, num_directions=len(predicted))
        classes = (scan.label & 0xFFFF).astype(np.int64)  # the upper half is the instance
        first, _ = first_objects(scan.points[:, :3].astype(np.float64), classes, grid, CAR.with_sensor_height(1.73))
        ahead = first < model.grid.radius
        beyond += int(((predicted > first + 0.5) & ahead).sum())
        total += int(ahead.sum())
        truth = np.minimum(depths, model.grid.radius)
        if len(truth) == len(predicted):
            accuracy.append(float((np.abs(predicted - truth) <= 0.5).mean()))
    return beyond, total, float(np.mean(accuracy)) if accuracy else float("nan")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("models", nargs="+")
    parser.add_argument("--seeds", type=int, default=4)
    parser.add_argument("--hedges", type=float, default=0.0, help="share of the sidewalk edge lined by hedges")
    parser.add_argument("--foliage-depth", type=float, default=0.0, help="m; foliage returns reach this deep")
    parser.add_argument("--foliage-gaps", type=float, default=0.0, help="share of beams that pass foliage")
    args = parser.parse_args()
    effects = SensorEffects(foliage_depth_m=args.foliage_depth, foliage_gaps=args.foliage_gaps)
    for path in args.models:
        beyond, total, accuracy = sim_gate(CADModel.load(path), args.seeds, {"hedges": args.hedges}, effects)
        real = kitti_gates(make_method(path)).get("kitti_beyond") if KITTI.exists() else None
        real_text = "absent" if real is None else f"{real:.1f}%"
        print(f"{path}: cad-sim beyond the first object {beyond}/{total} = {100 * beyond / max(total, 1):.1f}% "
              f"(accuracy {accuracy:.1%}); the real frame {real_text}")  # fmt: skip


if __name__ == "__main__":
    main()
