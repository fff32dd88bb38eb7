"""Objects a robot drives straight at: a VLP-16 0.8 m up closing in at 1 m/s on a boom barrier (its
7 cm bar 0.5, 0.7 or 0.9 m up), a table, a bench or a chair on flat ground, from 3, 2 and 1.5 m.

A thin bar shows in one ring or in none, the ground beneath and beyond it; a table top 0.72-0.75 m
up shows in the -1 degree ring from 2.9-4.6 m and the -3 degree ring from 1.0-1.5 m. In cad-nav's
sidewalk runs the shipped model of stop 41 cleared such a bar from 2.3 m in and drove into it
(docs/navigation.md). Each row is the share of the directions the object blocks whose border lies
within CORRECT_WITHIN of the exact truth, the mean over noise seeds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cad_layer.ground import Mount
from cad_train.common.profiles import UGV
from cad_train.data.metrics import CORRECT_WITHIN
from cad_train.sim import objects as ob
from cad_train.sim.ground import Ground
from cad_train.sim.ground_truth import accessible_depth
from cad_train.sim.lidar import simulate_scan
from cad_train.sim.objects import Path
from cad_train.sim.sensors import sensor_model
from cad_train.sim.world import World

SPEED = 1.0  # m/s: the history frames lie 0.1 m apart, behind the newest
OBJECTS = {
    "bar 0.5 m": (lambda rng: ob.barrier_of(1.5, 0.5), 0.0),
    "bar 0.7 m": (lambda rng: ob.barrier_of(1.5, 0.7), 0.0),
    "bar 0.9 m": (lambda rng: ob.barrier_of(1.5, 0.9), 0.0),
    "table": (ob.table, math.pi / 2),  # its long side across the way
    "bench": (ob.bench, math.pi / 2),
    "chair": (ob.chair, 0.0),
}
THIN = ("bar 0.5 m", "bar 0.7 m", "bar 0.9 m", "table")  # what every model loses somewhere (stop 45)
DISTANCES = (3.0, 2.0, 1.5)  # m from the sensor to the object's centre
SEEDS = tuple(range(6))
BEHIND = 1.0  # m: a direction is the object's where the truth stops within this beyond its centre


@dataclass(frozen=True)
class FacingRow:
    name: str
    distance: float
    within: float  # share of the object's directions within CORRECT_WITHIN of the truth
    directions: float  # how many directions the object blocks (mean over seeds)


def _scene(name: str, distance: float, seed: int) -> World:
    world = World("facing", Ground.flat(-40.0, -40.0, 40.0, 40.0), Path(np.array([[0.0, 0.0], [1.0, 0.0]]), 1.0))
    factory, yaw = OBJECTS[name]
    world.add(factory, np.random.default_rng(seed), distance, 0.0, yaw)
    return world


def _pose(x: float) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, 3] = [x, 0.0, UGV.sensor_height]
    return pose


def facing_rows(model, seeds: tuple[int, ...] = SEEDS, distances=DISTANCES, names=THIN) -> list[FacingRow]:
    """One row per object of `names` and distance (a `cad_layer.model.CADModel`)."""
    sensor = sensor_model("vlp16")
    angles = model.grid.direction_angles()
    poses = [_pose(-SPEED * 0.1 * k) for k in range(model.num_frames)]
    rows = []
    for name in names:
        for distance in distances:
            within, count = [], []
            for seed in seeds:
                world = _scene(name, distance, seed)
                primitives, ground = world.primitives_at(0.0), world.ground.native()
                rng = np.random.default_rng([seed, 7])
                frames = [simulate_scan(world, primitives, ground, sensor, p, rng).points for p in poses]
                depths, _ = model.infer(frames, poses, Mount(UGV.sensor_height))
                truth, _ = accessible_depth(world.ground, primitives, poses[0], angles, UGV, model.grid.radius)
                blocked = truth < distance + BEHIND
                within.append(float((np.abs(depths - truth)[blocked] <= CORRECT_WITHIN).mean()))
                count.append(int(blocked.sum()))
            rows.append(FacingRow(name, distance, float(np.mean(within)), float(np.mean(count))))
    return rows
