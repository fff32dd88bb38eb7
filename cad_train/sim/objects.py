"""Obstacles as vertical primitives (yawed boxes and cylinders), static or moving.

Each object has an id (> 0, the ground is 0), primitives in its own frame with heights above the
ground at its position, a SemanticKITTI class per primitive, a remission, and optionally a path
it walks or drives along (ping-pong at constant speed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

# SemanticKITTI classes used here (moving variants are the static class id + offset table below).
CAR, BICYCLE, PERSON, BICYCLIST = 10, 11, 30, 31
BUILDING, FENCE, OTHER_STRUCTURE, VEGETATION, TRUNK, POLE, TRAFFIC_SIGN, OTHER_OBJECT = 50, 51, 52, 70, 71, 80, 81, 99
MOVING_CLASS = {CAR: 252, BICYCLIST: 253, PERSON: 254, BICYCLE: 253}


@dataclass(frozen=True)
class Primitive:
    """A box (hx, hy half extents, yaw) or a cylinder (radius) in the object's frame."""

    kind: str  # "box" | "cylinder"
    x: float
    y: float
    z0: float  # above the object's ground
    z1: float
    semantic: int
    hx: float = 0.0
    hy: float = 0.0
    yaw: float = 0.0
    radius: float = 0.0
    swing: float = 0.0  # gait: this much forward/back offset (m) at the object's step frequency


@dataclass
class Path:
    """Waypoints (x, y) travelled at `speed` m/s, back and forth."""

    waypoints: np.ndarray
    speed: float
    phase: float = 0.0  # metres along the path at t = 0

    def __post_init__(self) -> None:
        self.waypoints = np.asarray(self.waypoints, dtype=np.float64)
        if self.waypoints.ndim != 2 or self.waypoints.shape[1] != 2 or len(self.waypoints) < 2:
            raise ValueError("Path: need at least two (x, y) waypoints")
        if not self.speed > 0:
            raise ValueError("Path: speed must be positive")
        self._lengths = np.linalg.norm(np.diff(self.waypoints, axis=0), axis=1)
        if (self._lengths <= 0).any():
            raise ValueError("Path: consecutive waypoints must differ")
        self._cumulative = np.concatenate([[0.0], np.cumsum(self._lengths)])

    @property
    def length(self) -> float:
        return float(self._cumulative[-1])

    def pose_at(self, t: float) -> tuple[float, float, float]:
        """(x, y, yaw) at time t; yaw faces the direction of travel. Before the path's start (a sweep
        fired before t = 0 by an ego with phase 0) it is still coming in along the first segment:
        back and forth would turn it round within that sweep and show its first frame rotated."""
        travelled = self.phase + self.speed * t
        if travelled < 0:
            a, b = self.waypoints[0], self.waypoints[1]
            x, y = a + travelled / self._lengths[0] * (b - a)
            return float(x), float(y), math.atan2(b[1] - a[1], b[0] - a[0])
        s = travelled % (2 * self.length)
        backwards = s > self.length
        s = 2 * self.length - s if backwards else s
        k = int(np.clip(np.searchsorted(self._cumulative, s, side="right") - 1, 0, len(self._lengths) - 1))
        a, b = self.waypoints[k], self.waypoints[k + 1]
        u = (s - self._cumulative[k]) / self._lengths[k]
        x, y = a + u * (b - a)
        yaw = math.atan2(b[1] - a[1], b[0] - a[0]) + (math.pi if backwards else 0.0)
        return float(x), float(y), yaw


@dataclass
class SceneObject:
    object_id: int
    name: str
    primitives: list[Primitive]
    remission: float
    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0
    path: Path | None = None
    thin: bool = False
    step_hz: float = 0.0  # gait frequency of swinging primitives
    extra: dict = field(default_factory=dict)

    @property
    def dynamic(self) -> bool:
        return self.path is not None

    def pose_at(self, t: float) -> tuple[float, float, float]:
        return self.path.pose_at(t) if self.path else (self.x, self.y, self.yaw)

    def semantic_of(self, primitive: Primitive) -> int:
        return MOVING_CLASS.get(primitive.semantic, primitive.semantic) if self.dynamic else primitive.semantic


def _cyl(x, y, r, z0, z1, semantic, swing=0.0) -> Primitive:
    return Primitive("cylinder", x, y, z0, z1, semantic, radius=r, swing=swing)


def _box(x, y, hx, hy, z0, z1, semantic, yaw=0.0) -> Primitive:
    return Primitive("box", x, y, z0, z1, semantic, hx=hx, hy=hy, yaw=yaw)


# Factories: (rng) -> (name, primitives, remission, thin, step_hz). Sizes are drawn per object.
def pole(rng):
    r, h = rng.uniform(0.04, 0.12), rng.uniform(2.5, 6.0)
    return "pole", [_cyl(0, 0, r, 0, h, POLE)], rng.uniform(0.3, 0.7), True, 0.0


def lamp_post(rng):
    h = rng.uniform(4.0, 7.0)
    return (
        "lamp_post",
        [_cyl(0, 0, rng.uniform(0.06, 0.12), 0, h, POLE), _box(0.6, 0, 0.7, 0.12, h - 0.3, h, POLE)],
        rng.uniform(0.3, 0.6),
        True,
        0.0,
    )


def sign(rng):
    h = rng.uniform(2.0, 2.8)
    return (
        "sign",
        [_cyl(0, 0, 0.035, 0, h, POLE), _box(0, 0, 0.03, 0.35, h - 0.7, h, TRAFFIC_SIGN)],
        rng.uniform(0.6, 0.95),
        True,
        0.0,
    )


def _post(rng, name: str, radius: tuple, height: tuple, semantic: int, remission: tuple, thin: bool):
    """One upright cylinder; draws radius, height, remission in that order."""
    primitive = _cyl(0, 0, rng.uniform(*radius), 0, rng.uniform(*height), semantic)
    return name, [primitive], rng.uniform(*remission), thin, 0.0


def bollard(rng):
    return _post(rng, "bollard", (0.07, 0.12), (0.6, 1.0), POLE, (0.3, 0.6), True)


def barrier(rng):
    """A boom barrier: two posts and a thin bar at knee-to-hip height."""
    return barrier_of(rng.uniform(1.0, 2.0), rng.uniform(0.5, 0.9), rng.uniform(0.4, 0.8))


def barrier_of(half: float, bar: float, remission: float = 0.6):
    """A boom barrier `half` m to either side of its centre (local y), its 7 cm bar from `bar` m up."""
    return (
        "barrier",
        [
            _cyl(0, -half, 0.05, 0, bar + 0.1, FENCE),
            _cyl(0, half, 0.05, 0, bar + 0.1, FENCE),
            _box(0, 0, 0.03, half, bar, bar + 0.07, FENCE),
        ],
        remission,
        True,
        0.0,
    )


def pedestrian(rng):
    h = rng.uniform(1.55, 1.9)
    leg = 0.5 * h
    return (
        "pedestrian",
        [
            _cyl(0, 0.1, 0.07, 0, leg, PERSON, swing=0.18),
            _cyl(0, -0.1, 0.07, 0, leg, PERSON, swing=-0.18),
            _box(0, 0, 0.12, 0.2, leg, 0.86 * h, PERSON),
            _cyl(0, 0, 0.1, 0.86 * h, h, PERSON),
        ],
        rng.uniform(0.1, 0.35),
        True,
        rng.uniform(1.6, 2.0),
    )


def cyclist(rng):
    return (
        "cyclist",
        [
            _box(0, 0, 0.85, 0.04, 0.05, 1.0, BICYCLE),
            _box(-0.1, 0, 0.2, 0.18, 1.0, 1.45, BICYCLIST),
            _cyl(-0.05, 0, 0.1, 1.45, 1.7, BICYCLIST),
        ],
        rng.uniform(0.15, 0.4),
        True,
        0.0,
    )


def car(rng):
    length, width = rng.uniform(3.8, 4.8), rng.uniform(1.7, 1.9)
    return (
        "car",
        [
            _box(0, 0, length / 2, width / 2, 0.2, 0.95, CAR),
            _box(-0.2, 0, length * 0.3, width / 2 - 0.05, 0.95, rng.uniform(1.4, 1.55), CAR),
        ],
        rng.uniform(0.02, 0.12),
        False,
        0.0,
    )


def tree(rng):
    trunk_top = rng.uniform(2.2, 3.0)
    return (
        "tree",
        [
            _cyl(0, 0, rng.uniform(0.1, 0.25), 0, trunk_top + 0.5, TRUNK),
            _cyl(0, 0, rng.uniform(1.2, 2.5), trunk_top, trunk_top + rng.uniform(2.0, 4.0), VEGETATION),
        ],
        rng.uniform(0.25, 0.4),
        True,
        0.0,
    )


def bush(rng):
    return (
        "bush",
        [_box(0, 0, rng.uniform(0.4, 1.5), rng.uniform(0.4, 1.0), 0, rng.uniform(0.5, 1.2), VEGETATION)],
        rng.uniform(0.25, 0.4),
        False,
        0.0,
    )


def hedge(length: float, depth: float, bottom: float, top: float):
    """A hedge or a shrub bed along x: foliage boxes 0.6-1.6 m long, each a little higher or lower,
    from `bottom` (bare stems below; 0 where the leaves reach the ground) to about `top`."""

    def make(rng):
        pieces, x = [], -length / 2
        while x < length / 2 - 1e-6:
            w = min(rng.uniform(0.6, 1.6), length / 2 - x)
            height = max(bottom + 0.3, top * rng.uniform(0.85, 1.15))
            hy = depth / 2 * rng.uniform(0.8, 1.0)
            pieces.append(_box(x + w / 2, rng.uniform(-0.1, 0.1) * depth, w / 2, hy, bottom, height, VEGETATION))
            x += w
        return "hedge", pieces, rng.uniform(0.2, 0.4), False, 0.0

    return make


def rock(rng):
    """A boulder or a stump off the trail: low, but above any step height."""
    size, height = rng.uniform(0.25, 0.6), rng.uniform(0.15, 0.6)
    return (
        "rock",
        [_box(0, 0, size, size * rng.uniform(0.6, 1.0), 0, height, OTHER_OBJECT)],
        rng.uniform(0.15, 0.35),
        False,
        0.0,
    )


def bench(rng):
    return (
        "bench",
        [
            _box(0, 0, 0.9, 0.25, 0.42, 0.47, OTHER_OBJECT),
            _box(0, 0.22, 0.9, 0.03, 0.47, 0.85, OTHER_OBJECT),
            _box(-0.8, 0, 0.04, 0.22, 0, 0.42, OTHER_OBJECT),
            _box(0.8, 0, 0.04, 0.22, 0, 0.42, OTHER_OBJECT),
        ],
        rng.uniform(0.2, 0.4),
        False,
        0.0,
    )


def table(rng):
    hx, hy, h = rng.uniform(0.5, 0.9), rng.uniform(0.4, 0.6), rng.uniform(0.72, 0.76)
    legs = [
        _cyl(sx * (hx - 0.05), sy * (hy - 0.05), 0.025, 0, h - 0.03, OTHER_OBJECT) for sx in (-1, 1) for sy in (-1, 1)
    ]
    return "table", [_box(0, 0, hx, hy, h - 0.03, h, OTHER_OBJECT), *legs], rng.uniform(0.3, 0.6), False, 0.0


def chair(rng):
    legs = [_cyl(sx * 0.2, sy * 0.2, 0.015, 0, 0.45, OTHER_OBJECT) for sx in (-1, 1) for sy in (-1, 1)]
    return (
        "chair",
        [_box(0, 0, 0.22, 0.22, 0.43, 0.47, OTHER_OBJECT), _box(-0.21, 0, 0.02, 0.22, 0.47, 0.9, OTHER_OBJECT), *legs],
        rng.uniform(0.2, 0.5),
        True,
        0.0,
    )


def shelf(rng):
    return (
        "shelf",
        [_box(0, 0, rng.uniform(0.4, 1.0), 0.2, 0, rng.uniform(1.2, 2.0), OTHER_OBJECT)],
        rng.uniform(0.3, 0.6),
        False,
        0.0,
    )


def column(rng):
    return "column", [_cyl(0, 0, rng.uniform(0.15, 0.3), 0, 4.0, OTHER_STRUCTURE)], rng.uniform(0.3, 0.5), True, 0.0


def trash_can(rng):
    """A wheelie bin or a street litter bin: what the paper's robot met on its sidewalk."""
    return _post(rng, "trash_can", (0.22, 0.35), (0.8, 1.1), OTHER_OBJECT, (0.1, 0.4), False)


def traffic_cone(rng):
    """Low and narrow, below a 0.3 m height band's top but far above the step height."""
    h = rng.uniform(0.45, 0.75)
    return (
        "traffic_cone",
        [_box(0, 0, 0.18, 0.18, 0, 0.04, OTHER_OBJECT), _cyl(0, 0, 0.1, 0.04, h, OTHER_OBJECT)],
        rng.uniform(0.5, 0.9),
        True,
        0.0,
    )


def pallet(rng):
    """A 1.2 x 0.8 m pallet, 0.15 m high, loaded to 0.8-1.6 m or empty: an empty one is a low deck a
    0.3 m height band's floor lets by but a robot's wheels do not climb."""
    deck = _box(0, 0, 0.6, 0.4, 0, 0.15, OTHER_OBJECT)
    if rng.random() < 0.4:
        return "pallet", [deck], rng.uniform(0.3, 0.5), False, 0.0
    load = _box(0, 0, rng.uniform(0.5, 0.6), rng.uniform(0.35, 0.4), 0.15, rng.uniform(0.8, 1.6), OTHER_OBJECT)
    return "pallet", [deck, load], rng.uniform(0.2, 0.6), False, 0.0


def forklift(rng):
    """A counterbalance forklift driving forks first: its body, the mast, and forks 5-12 cm above
    the floor reaching 1.1 m ahead of the mast (low, thin, and the first thing to meet a robot)."""
    height = rng.uniform(2.0, 2.3)
    return (
        "forklift",
        [
            _box(0, 0, 1.0, 0.55, 0.1, 1.3, CAR),
            _box(-0.4, 0, 0.5, 0.5, 1.3, height, CAR),  # the overhead guard over the seat
            _box(1.08, 0, 0.08, 0.4, 0.05, height, CAR),  # the mast
            _box(1.7, -0.25, 0.55, 0.06, 0.05, 0.12, CAR),  # the forks
            _box(1.7, 0.25, 0.55, 0.06, 0.05, 0.12, CAR),
        ],
        rng.uniform(0.3, 0.6),
        False,
        0.0,
    )


def wall_box(hx: float, hy: float, height: float, semantic: int = BUILDING):
    """Not random: walls and buildings come from the scenario's layout."""

    def make(rng):
        return "wall", [_box(0, 0, hx, hy, 0, height, semantic)], rng.uniform(0.15, 0.3), False, 0.0

    return make
