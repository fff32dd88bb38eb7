"""People and cyclists that do not walk through the ego.

cad-sim's walkers keep their lanes whatever the ego does, and the ego drives its path blind to
them: in the labeller's VLP-16 corridor recording a person came within 1 m of the LiDAR in 15 of
its 40 frames and stood inside the robot in 6, where the exact truth ends every direction at 0 m
(docs/autolabel.md). Real people pass a
robot, they do not walk through it. `keep_clear_of_ego` moves each walker that would come within
reach of the ego during a sequence along its own path in time (its phase), by the smallest shift
that keeps it clear at every frame: it still crosses the ego's path, before or after the ego.
"""

from __future__ import annotations

import math

import numpy as np

from cad_train.sim.world import World

WALKERS = ("pedestrian", "cyclist")
# m between a walker's centre and the sensor's axis: the ego's half length and the walker's half width
CLEARANCE = {"ugv": 1.0, "car": 2.6}
SHIFT_STEP = 0.5  # s of the walker's own walking per tried shift
SHIFTS = 40  # tried each way: up to 20 s earlier or later


def keep_clear_of_ego(world: World, times: np.ndarray, sensor_height: float, clearance: float) -> int:
    """Shifts the walkers of `world` that come within `clearance` m of the ego at any of `times`;
    a walker no shift clears leaves the world. Returns how many were moved or removed."""
    ego = np.array([world.ego_pose(float(t), sensor_height)[:2, 3] for t in times])
    changed, kept = 0, []
    for obj in world.objects:
        if obj.name not in WALKERS or obj.path is None or _nearest(obj.path, times, ego) >= clearance:
            kept.append(obj)
            continue
        changed += 1
        start = obj.path.phase
        step = obj.path.speed * SHIFT_STEP
        for k in range(1, SHIFTS + 1):
            shifted = [s for s in (start + k * step, start - k * step) if _clear_at(obj.path, s, times, ego, clearance)]
            if shifted:
                obj.path.phase = shifted[0]
                kept.append(obj)
                break
        # else: nowhere clear along its lane (_clear_at restores the phase): it leaves
    world.objects[:] = kept
    return changed


def _nearest(path, times: np.ndarray, ego: np.ndarray) -> float:
    return min(math.hypot(*(np.array(path.pose_at(float(t))[:2]) - e)) for t, e in zip(times, ego, strict=True))


def _clear_at(path, phase: float, times: np.ndarray, ego: np.ndarray, clearance: float) -> bool:
    if phase + path.speed * float(times[0]) < 0:  # it would come in from beyond its lane's start
        return False
    start, path.phase = path.phase, phase
    try:
        return _nearest(path, times, ego) >= clearance
    finally:
        path.phase = start
