"""Objects that stand on ground that is there (`SensorEffects.objects_on_the_ground`).

cad-sim sets an object on the ground under its centre, and at height 0 where that is a void. In
the stair hall a person whose lane crossed the stairwell's open side walked on air beside the
stairs, and the hall's side walls ran on over the gallery, their foot hanging at floor level above
the lower hall. Both are ground to a labeller (a walker's feet, a wall's lowest returns), and
neither can be real (docs/autolabel.md, stop 49). With the fix, a walker keeps to the longest
stretch of its lane that has ground under it, and a wall that runs on over a void goes down into
it.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from cad_train.sim.objects import Path, SceneObject
from cad_train.sim.walkers import WALKERS
from cad_train.sim.world import World

STEP = 0.1  # m between the samples taken along a lane or a wall
MIN_LANE = 2.0  # m: a walker with less ground than this along its lane leaves the world
LANE_MARGIN = 0.4  # m kept between a walker's centre and the void: about half a person's width
WALL_BELOW = 6.0  # m a wall over a void reaches below its foot: deeper than any drop the scenes draw


def stand_on_the_ground(world: World) -> tuple[int, int]:
    """Shortens the lanes of the walkers of `world` that cross a void (or removes those left with
    under MIN_LANE m) and takes its walls that run on over a void down into it. Returns (walkers
    changed, walls taken down)."""
    walkers = walls = 0
    kept = []
    for obj in world.objects:
        if obj.name in WALKERS and obj.path is not None:
            lane = _lane_on_the_ground(world, obj.path)
            if lane is not obj.path:
                walkers += 1
                if lane is None:
                    continue
                obj.path = lane
        elif obj.name == "wall" and obj.path is None and len(obj.primitives) == 1:
            walls += _down_into_the_void(world, obj)
        kept.append(obj)
    world.objects[:] = kept
    return walkers, walls


def _lane_on_the_ground(world: World, path: Path) -> Path | None:
    """`path` itself where ground lies under all of it; else the longest stretch with ground, short
    of the void by LANE_MARGIN (None: none as long as MIN_LANE)."""
    s = np.append(np.arange(0.0, path.length, STEP), path.length)
    xy = _along(path, s)
    ground = ~_over_a_void(world, xy)
    if ground.all():
        return path
    start, stop = _longest_run(ground)
    s0, s1 = s[start] + LANE_MARGIN * (start > 0), s[stop - 1] - LANE_MARGIN * (stop < len(s))
    if s1 - s0 < MIN_LANE:
        return None
    inner = [w for w, c in zip(path.waypoints, _cumulative(path), strict=True) if s0 < c < s1]
    points = np.array([_along(path, np.array([s0]))[0], *inner, _along(path, np.array([s1]))[0]])
    return Path(points, path.speed, path.phase % (2 * (s1 - s0)))


def _down_into_the_void(world: World, obj: SceneObject) -> int:
    """A one-box wall whose long side runs on over a void reaches WALL_BELOW m below its foot, as a
    real wall goes on down beside a gallery (cut short instead, the rays that passed a walker
    before it would end on nothing, and the walker stood as a lasting obstacle); 1 if it did."""
    (box,) = obj.primitives
    if box.kind != "box":
        return 0
    long_x = box.hx >= box.hy
    half = box.hx if long_x else box.hy
    angle = obj.yaw + box.yaw + (0.0 if long_x else math.pi / 2)
    c, s = math.cos(obj.yaw), math.sin(obj.yaw)
    centre = np.array([obj.x + c * box.x - s * box.y, obj.y + s * box.x + c * box.y])
    t = np.arange(-half, half + STEP / 2, STEP)
    xy = centre + t[:, None] * np.array([math.cos(angle), math.sin(angle)])
    if not _over_a_void(world, xy).any():
        return 0
    obj.primitives = [replace(box, z0=box.z0 - WALL_BELOW)]
    return 1


def _over_a_void(world: World, xy: np.ndarray) -> np.ndarray:
    """Whether each (x, y) lies over a void of the ground's field (beyond the field is no void: a
    street's buildings reach its edge)."""
    g = world.ground
    ny, nx = g.surface.shape
    inside = (xy[:, 0] >= g.x0) & (xy[:, 0] < g.x0 + nx * g.resolution)
    inside &= (xy[:, 1] >= g.y0) & (xy[:, 1] < g.y0 + ny * g.resolution)
    return inside & np.isnan(g.height_at(xy[:, 0], xy[:, 1]))


def _along(path: Path, s: np.ndarray) -> np.ndarray:
    """(x, y) at `s` m along the path's waypoints."""
    w, cumulative = path.waypoints, _cumulative(path)
    k = np.clip(np.searchsorted(cumulative, s, side="right") - 1, 0, len(w) - 2)
    u = ((s - cumulative[k]) / (cumulative[k + 1] - cumulative[k]))[:, None]
    return w[k] + u * (w[k + 1] - w[k])


def _cumulative(path: Path) -> np.ndarray:
    """Metres along the path at each of its waypoints."""
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path.waypoints, axis=0), axis=1))])


def _longest_run(mask: np.ndarray) -> tuple[int, int]:
    """[start, stop) of the longest run of True in `mask` (which holds at least one)."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(np.int8), [0]])))
    starts, stops = edges[::2], edges[1::2]
    k = int(np.argmax(stops - starts))
    return int(starts[k]), int(stops[k])
