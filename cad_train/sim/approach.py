"""Routes that drive head-on at a border: a drop, a stair edge, a curb, an object.

Each scene family's own path passes most of its hazards side-on: the stair hall's runs beside the
stairwell, the canal's along the quay. A robot has to stop at a drop it faces, from 7 m down to
under 1 m, and at its edge while it waits, where a VLP-16 0.8 m up no longer sees the floor before
it (docs/navigation.md). `head_on_path` finds such borders with the exact ground truth and aims a
straight route at one of them.
"""

from __future__ import annotations

import math

import numpy as np

from cad_train.common.profiles import VehicleProfile
from cad_train.data.labels import FREE, NEGATIVE
from cad_train.sim.generate import within_margin
from cad_train.sim.ground_truth import accessible_depth
from cad_train.sim.objects import Path
from cad_train.sim.world import World

POSITIONS, HEADINGS = 24, 24  # start points drawn on the family's path, headings tried at each
STOP = (0.3, 7.0)  # m between the sensor and the border at the route's end: the blind zone rows' range
DROP_SHARE = 0.6  # where a world has drops in reach, this share of its routes aims at one


def _level_pose(world: World, x: float, y: float, height: float) -> np.ndarray:
    pose = np.eye(4)
    ground = world.ground.height_at(np.array([x]), np.array([y]))[0]
    pose[:3, 3] = [x, y, (0.0 if np.isnan(ground) else ground) + height]
    return pose


def head_on_path(
    world: World,
    vehicle: VehicleProfile,
    radius: float,
    duration: float,
    rng: np.random.Generator,
    speed: float | None = None,
) -> Path | None:
    """A straight route at `speed` (default the world's path speed) that ends `STOP` m before a
    border it faces; None where no border lies within reach of the family's path. It starts on that
    path (drivable ground) and runs along a ray the truth calls drivable up to the border, so the
    ego never passes one."""
    path = world.ego_path
    speed = path.speed if speed is None else speed
    margin = radius + 0.5  # as check_margin asks of every pose
    primitives = world.primitives_at(0.0)
    headings = rng.uniform(-math.pi, math.pi, (POSITIONS, HEADINGS))
    stops = rng.uniform(*STOP, (POSITIONS, HEADINGS))
    travel = speed * duration + 0.05  # the route outlasts the sequence: no turn at its end
    found = []  # (start xy, end xy, whether the border is a drop)
    for k, s in enumerate(rng.uniform(0.0, path.length, POSITIONS)):
        x, y, _ = path.pose_at((s - path.phase) / path.speed)  # s m along the family's path
        depth, category = accessible_depth(
            world.ground, primitives, _level_pose(world, x, y, vehicle.sensor_height), headings[k], vehicle, radius
        )
        for heading, d, c, stop in zip(headings[k], depth, category, stops[k], strict=True):
            if c == FREE or d < stop + travel:
                continue
            end = (x + (d - stop) * math.cos(heading), y + (d - stop) * math.sin(heading))
            start = (end[0] - travel * math.cos(heading), end[1] - travel * math.sin(heading))
            if within_margin(world, *start, margin) and within_margin(world, *end, margin):
                found.append((start, end, bool(c == NEGATIVE)))
    if not found:
        return None
    drops = [f for f in found if f[2]]
    pool = drops if drops and rng.random() < DROP_SHARE else found
    start, end, _ = pool[int(rng.integers(len(pool)))]
    return Path(np.array([start, end]), speed)
