"""Where does a model lose a drop as the robot closes in? The stair hall of `cad-nav`, the robot
facing the stairwell from 7 m down to 1 m, a still robot's f + 1 frames: the model's border in the
forward directions against the exact ground truth, and the share of them within 0.5 m.

    build/venv/bin/python tools/nav_blind_zone.py [MODEL.pt]

A VLP-16 0.8 m up has no ground return nearer than 3 m (its lowest beam, -15 deg): a drop inside
that ring shows only as lower ground beyond it.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from cad_layer.model import SHIPPED_MODEL, CADModel
from cad_train.nav.robot import planar
from cad_train.nav.scenarios import build_scenario
from cad_train.sim.ground_truth import accessible_depth
from cad_train.sim.lidar import simulate_scan
from cad_train.sim.sensors import sensor_model

STAIR_EDGE_X = 1.0  # the stair hall's first step down (cad_train/sim/scenarios.py)
FORWARD_DEG = 20.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("model", nargs="?", type=Path, default=SHIPPED_MODEL)
    args = parser.parse_args()
    model = CADModel.load(args.model)
    built = build_scenario("stairhall", "static", 0)
    world, sensor = built.world, sensor_model("vlp16")
    ground, rng = world.ground.native(), np.random.default_rng(0)
    angles = model.grid.direction_angles()
    forward = np.abs(angles) < np.radians(FORWARD_DEG)
    primitives = world.primitives_at(0.0)
    print(f"{args.model.name}: forward directions (|phi| < {FORWARD_DEG:.0f} deg) facing the stairwell")
    print("| distance to the edge (m) | truth, median (m) | model, median (m) | within 0.5 m | model's confidence |")
    print("|---|---|---|---|---|")
    for distance in (7.0, 5.0, 4.0, 3.0, 2.0, 1.0):
        x = STAIR_EDGE_X - distance
        poses = [planar(x, -0.5, 0.0, built.vehicle.sensor_height) for _ in range(model.num_frames)]
        frames = [simulate_scan(world, primitives, ground, sensor, p, rng).points for p in poses]
        depths, confidence = model.infer(frames, poses, sensor_height=built.vehicle.sensor_height)
        truth, _ = accessible_depth(world.ground, primitives, poses[0], angles, built.vehicle, model.grid.radius)
        good = np.abs(depths[forward] - truth[forward]) <= 0.5
        print(f"| {distance:.0f} | {np.median(truth[forward]):.1f} | {np.median(depths[forward]):.1f} "
              f"| {100 * good.mean():.0f}% | {np.mean(confidence[forward]):.2f} |")  # fmt: skip


if __name__ == "__main__":
    main()
