"""Objects dropped on the ego's way ahead: a boom barrier across it, a table, a bench, a chair, a
bin, a cone, a bollard, a sign, as cad-nav drops them on a robot's route; and none standing where
the ego drives (`clear_the_way`).

The scene families place such things beside the ego's path, and a street's barriers stand across
its sidewalks, where only tall-mount robots drive. A VLP-16 0.8 m up met a barrier's 7 cm bar
head-on in cad-nav's sidewalk runs: the bar shows in one ring or none, ground shows beneath and
beyond it, and the shipped model of stop 41 cleared it from 2.3 m in and drove into it in 4 of 20
runs (docs/navigation.md). `drop_on_path` places 1-3 of them ahead of where a sequence ends, where
the exact truth finds the way there drivable, none within reach of the ego during the sequence.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from cad_train.common.profiles import VehicleProfile
from cad_train.data.labels import FREE
from cad_train.sim import objects as ob
from cad_train.sim.ground_truth import accessible_depth
from cad_train.sim.objects import SceneObject
from cad_train.sim.world import World

AHEAD = (0.6, 6.0)  # m from the sequence's last sensor position to the first object's near side
FURTHER = (1.5, 4.0)  # m between one object's near side and the next one's
ACROSS = 0.8  # m: objects sit up to this far to either side of the heading
CLEARANCE = 0.6  # m between every sensor position of the sequence and an object (a UGV's half diagonal)
COUNT = (1, 3)
# m: a static object's footprint this near the sensor's axis stands inside the ego (a UGV's body
# reaches further from its LiDAR; the labeller's footprint, MapSettings.footprint). A head-on world
# ends 0.3 m or more before its border, so this takes none of those borders away.
INSIDE = 0.25
# Drawn by weight: the bar and the table top are what the models lose (docs/navigation.md, stop 45)
FACTORIES = ((ob.barrier, 3), (ob.table, 2), (ob.bench, 1), (ob.chair, 1), (ob.trash_can, 1),
             (ob.traffic_cone, 1), (ob.bollard, 1), (ob.sign, 1))  # fmt: skip


def footprint_distance(obj: SceneObject, x: float, y: float) -> float:
    """Metres from (x, y) to the nearest of a static object's primitive footprints; 0 inside one."""
    c, s = math.cos(obj.yaw), math.sin(obj.yaw)
    u, v = c * (x - obj.x) + s * (y - obj.y), -s * (x - obj.x) + c * (y - obj.y)  # the object's frame
    best = math.inf
    for p in obj.primitives:
        du, dv = u - p.x, v - p.y
        if p.kind == "cylinder":
            best = min(best, max(math.hypot(du, dv) - p.radius, 0.0))
        else:
            cp, sp = math.cos(p.yaw), math.sin(p.yaw)
            a, b = cp * du + sp * dv, -sp * du + cp * dv
            best = min(best, math.hypot(max(abs(a) - p.hx, 0.0), max(abs(b) - p.hy, 0.0)))
    return best


def clear_the_way(world: World, poses: list[np.ndarray], vehicle_height: float) -> int:
    """Removes the static objects of `world` whose footprint in the vehicle's band (a primitive
    starting below `vehicle_height`: not a ceiling, a crown or a lamp's arm above the ego) comes
    within INSIDE of the sensor at any of `poses`; returns how many. cad-sim's canal stands its
    bollards, poles and signs anywhere across the path, so its ego drove through one, and the
    exact truth ended every direction at 0 m for a dozen frames (docs/autolabel.md, stop 50)."""
    kept = []
    for obj in world.objects:
        low = [p for p in obj.primitives if p.z0 < vehicle_height]
        if obj.path is None and low:
            body = replace(obj, primitives=low)
            if any(footprint_distance(body, p[0, 3], p[1, 3]) < INSIDE for p in poses):
                continue
        kept.append(obj)
    removed = len(world.objects) - len(kept)
    world.objects[:] = kept
    return removed


def _depth_at(world: World, t: float, pose: np.ndarray, angle: float, vehicle: VehicleProfile, radius: float) -> float:
    """The exact truth's border at `angle` (rad, the pose's frame); inf where free to `radius`."""
    angles = np.array([angle])
    depth, category = accessible_depth(world.ground, world.primitives_at(t), pose, angles, vehicle, radius)
    return math.inf if category[0] == FREE else float(depth[0])


def drop_on_path(
    world: World, poses: list[np.ndarray], t_end: float, vehicle: VehicleProfile, radius: float,
    rng: np.random.Generator,
) -> int:  # fmt: skip
    """Adds 1-3 objects to `world` ahead of the last of `poses` (the sequence's sensor poses, the
    last at `t_end`); returns how many. An object stays only where the truth, with the ones before
    it, finds it the first border on the ray to its centre (not a wall, a drop or water before it),
    and where it keeps CLEARANCE from every pose."""
    last = poses[-1]
    x, y = last[0, 3], last[1, 3]
    heading = math.atan2(last[1, 0], last[0, 0])
    factories = [f for f, _ in FACTORIES]
    weights = np.array([w for _, w in FACTORIES], np.float64)
    near = float(rng.uniform(*AHEAD))
    placed = 0
    for _ in range(int(rng.integers(COUNT[0], COUNT[1] + 1))):
        factory = factories[int(rng.choice(len(factories), p=weights / weights.sum()))]
        across = float(rng.uniform(-ACROSS, ACROSS))
        # a barrier's bar lies across the way (its local y); everything else turned at random
        yaw = heading if factory is ob.barrier else float(rng.uniform(-math.pi, math.pi))
        obj = world.add(factory, rng, x, y, yaw)  # placed below, once its depth along the heading is known
        depth = _reach(obj, heading)
        centre = near + depth
        obj.x = x + centre * math.cos(heading) - across * math.sin(heading)
        obj.y = y + centre * math.sin(heading) + across * math.cos(heading)
        # the first border on the ray to its centre must be the object itself: not a wall, a drop or water
        towards = math.atan2(obj.y - y, obj.x - x) - heading
        first = _depth_at(world, t_end, last, towards, vehicle, radius)
        if first < footprint_distance(obj, x, y) - 0.1 or not _clear(obj, poses):
            world.objects.pop()
            break
        placed += 1
        near = centre + depth + float(rng.uniform(*FURTHER))
    return placed


def _reach(obj: SceneObject, heading: float) -> float:
    """Half the object's extent along `heading`, from its primitives at the origin."""
    c, s = math.cos(heading - obj.yaw), math.sin(heading - obj.yaw)
    reach = 0.0
    for p in obj.primitives:
        if p.kind == "cylinder":
            reach = max(reach, abs(c * p.x + s * p.y) + p.radius)
        else:
            cp, sp = math.cos(p.yaw), math.sin(p.yaw)
            along = abs(c * p.x + s * p.y) + p.hx * abs(c * cp + s * sp) + p.hy * abs(-c * sp + s * cp)
            reach = max(reach, along)
    return reach


def _clear(obj: SceneObject, poses: list[np.ndarray]) -> bool:
    return all(footprint_distance(obj, p[0, 3], p[1, 3]) >= CLEARANCE for p in poses)
