"""Where does a model lose a drop as the robot closes in? The stair hall of `cad-nav`, the robot
facing the stairwell from 7 m down to 1 m, a still robot's f + 1 frames: the model's border in the
forward directions against the exact ground truth.

A VLP-16 0.8 m up has no ground return nearer than 3 m (its lowest beam, -15 deg): a drop inside
that ring shows only as lower ground beyond it (docs/navigation.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cad_layer.ground import Mount
from cad_train.nav.robot import planar
from cad_train.nav.scenarios import build_scenario
from cad_train.sim.ground_truth import accessible_depth
from cad_train.sim.lidar import simulate_scan
from cad_train.sim.sensors import sensor_model

STAIR_EDGE_X = 1.0  # the stair hall's first step down (cad_train/sim/scenarios.py)
FORWARD_DEG = 20.0
DISTANCES = (7.0, 5.0, 4.0, 3.0, 2.0, 1.0)


@dataclass(frozen=True)
class BlindZoneRow:
    distance: float  # m from the robot to the stairwell's edge
    truth_median: float
    model_median: float
    within: float  # share of the forward directions within 0.5 m of the truth
    confidence: float


def blind_zone_rows(model, distances=DISTANCES, seeds: tuple[int, ...] = (0,)) -> list[BlindZoneRow]:
    """One row per distance; with several `seeds` (the scans' noise, each seed's scans drawn over the
    distances in turn), each row's figures are their means over the seeds."""
    built = build_scenario("stairhall", "static", 0)
    world, sensor = built.world, sensor_model("vlp16")
    ground = world.ground.native()
    angles = model.grid.direction_angles()
    forward = np.abs(angles) < np.radians(FORWARD_DEG)
    primitives = world.primitives_at(0.0)
    figures = np.zeros((len(distances), 4))
    for seed in seeds:
        rng = np.random.default_rng(seed)
        for k, distance in enumerate(distances):
            x = STAIR_EDGE_X - distance
            poses = [planar(x, -0.5, 0.0, built.vehicle.sensor_height) for _ in range(model.num_frames)]
            frames = [simulate_scan(world, primitives, ground, sensor, p, rng).points for p in poses]
            depths, confidence = model.infer(frames, poses, Mount(built.vehicle.sensor_height))
            truth, _ = accessible_depth(world.ground, primitives, poses[0], angles, built.vehicle, model.grid.radius)
            good = np.abs(depths[forward] - truth[forward]) <= 0.5
            figures[k] += [np.median(truth[forward]), np.median(depths[forward]), good.mean(),
                           np.mean(confidence[forward])]  # fmt: skip
    figures /= len(seeds)
    return [BlindZoneRow(d, *map(float, f)) for d, f in zip(distances, figures, strict=True)]
