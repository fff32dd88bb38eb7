"""The paper's four navigation scenarios as cad-sim worlds, each with a route, a start and a goal.

The route is what a GPS track or a 2D static map would give: it follows the way but knows nothing
of the obstacles on it, and in the stair hall it runs straight over the stairwell a 2D map cannot
see. Static obstacles are dropped on the route; the dynamic mode adds pedestrians that cross it
and walk along it towards the robot. A world whose goal cannot be reached (by the exact geometry)
is drawn again from the next sub-seed, so every seed gives a run that can succeed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from cad_train.common.profiles import UGV, VehicleProfile
from cad_train.nav.costmap import RESOLUTION
from cad_train.nav.planner import PlannerParams
from cad_train.nav.robot import RobotSpec
from cad_train.nav.terrain import Terrain
from cad_train.sim import objects as ob
from cad_train.sim.objects import Path
from cad_train.sim.scenarios import build_world
from cad_train.sim.world import World

MODES = ("static", "dynamic")
ATTEMPTS = 20  # sub-seeds tried for a reachable goal
# The room the planner needs in a gap: its footprint circles, its margin and one costmap cell (a
# gap's edges fall anywhere in a cell). A 1.0 m gap between objects fits the 0.7 m robot but not
# the planner, whose oracle then stood in front of it (corridor seed 9).
PASSAGE = RobotSpec().circles()[1] + PlannerParams().margin + RESOLUTION


@dataclass
class NavScenario:
    name: str
    mode: str
    seed: int
    world: World
    route: np.ndarray  # (N, 2) waypoints, start first, goal last
    start_yaw: float
    time_limit: float  # s
    vehicle: VehicleProfile = UGV
    notes: dict = field(default_factory=dict)

    @property
    def start(self) -> np.ndarray:
        return self.route[0]

    @property
    def goal(self) -> np.ndarray:
        return self.route[-1]

    @property
    def route_length(self) -> float:
        return float(np.linalg.norm(np.diff(self.route, axis=0), axis=1).sum())


@dataclass(frozen=True)
class _Layout:
    family: str
    params: dict
    route: np.ndarray
    obstacles: tuple  # factories dropped on the route
    count: tuple[int, int]  # how many, at least / at most
    spread: float  # m, their offset across the route


def _straight(x0: float, y0: float, x1: float, y1: float) -> np.ndarray:
    return np.array([[x0, y0], [x1, y1]], np.float64)


def _driveway(rng: np.random.Generator) -> _Layout:
    length = rng.uniform(25, 35)
    x0 = rng.uniform(-30, -5 - length / 2)
    y = 0.5 + rng.uniform(-0.3, 0.3)  # the lane cad-sim keeps clear, with a GPS-like offset
    params = {"ego_on": "road", "clear_ego_track": True, "moving_cars": 0, "cyclists": 0, "pedestrians": 0}
    return _Layout(
        "street", params, _straight(x0, y, x0 + length, y), (ob.trash_can, ob.traffic_cone, ob.bollard), (2, 3), 1.2
    )


def _sidewalk(rng: np.random.Generator) -> _Layout:
    width = rng.uniform(3.0, 4.0)
    length = rng.uniform(25, 35)
    x0 = rng.uniform(-30, -5 - length / 2)
    y = 3.5 + width / 2 + rng.uniform(-0.3, 0.3)
    params = {"ego_on": "sidewalk", "sidewalk_width": width, "moving_cars": 0, "cyclists": 0, "pedestrians": 0}
    return _Layout("street", params, _straight(x0, y, x0 + length, y), (ob.trash_can, ob.bollard, ob.sign), (2, 3), 0.8)


def _corridor(rng: np.random.Generator) -> _Layout:
    length = rng.uniform(24, 30)
    x0 = -length / 2
    params = {"length": 40.0, "half_width": rng.uniform(1.6, 2.2), "pedestrians": 0}
    return _Layout(
        "indoor_corridor", params, _straight(x0, 0.0, x0 + length, 0.3), (ob.chair, ob.trash_can, ob.table), (1, 2), 0.5
    )


def _stair_hall(rng: np.random.Generator) -> _Layout:
    # Straight from one side of the hall to the other, over the stairwell (x 1..6.4, |y| < 2).
    y0, y1 = rng.uniform(-1.0, 1.0, 2)
    params = {"size": 24.0, "pedestrians": 0}
    return _Layout(
        "stair_hall", params, _straight(-10.5, y0, 10.0, y1), (ob.bench, ob.trash_can, ob.bollard), (1, 2), 0.8
    )


LAYOUTS = {"driveway": _driveway, "sidewalk": _sidewalk, "corridor": _corridor, "stairhall": _stair_hall}
OUTDOOR = {"driveway": True, "sidewalk": True, "corridor": False, "stairhall": False}


def _along(route: np.ndarray, s: float) -> tuple[np.ndarray, np.ndarray]:
    """Point and unit direction at arc length s."""
    seg = np.diff(route, axis=0)
    lengths = np.linalg.norm(seg, axis=1)
    k = int(np.clip(np.searchsorted(np.cumsum(lengths), s), 0, len(seg) - 1))
    u = (s - (np.cumsum(lengths)[k] - lengths[k])) / lengths[k]
    return route[k] + u * seg[k], seg[k] / lengths[k]


def _add_obstacles(world: World, layout: _Layout, rng: np.random.Generator, length: float) -> None:
    count = int(rng.integers(layout.count[0], layout.count[1] + 1))
    for s in np.sort(rng.uniform(5.0, length - 5.0, count)):
        point, direction = _along(layout.route, s)
        normal = np.array([-direction[1], direction[0]])
        x, y = point + normal * rng.uniform(-layout.spread, layout.spread)
        world.add(layout.obstacles[int(rng.integers(len(layout.obstacles)))], rng, x, y, rng.uniform(-math.pi, math.pi))


def _add_pedestrians(world: World, route: np.ndarray, rng: np.random.Generator, length: float) -> None:
    """Two or three crossing the route ahead of the robot, one or two walking along it towards it."""
    for s in rng.uniform(6.0, length - 4.0, int(rng.integers(2, 4))):
        point, direction = _along(route, s)
        normal = np.array([-direction[1], direction[0]])
        half = rng.uniform(2.5, 4.0)
        path = Path(np.array([point - normal * half, point + normal * half]), float(rng.uniform(0.8, 1.3)))
        path.phase = float(rng.uniform(0, 2 * path.length))
        world.add(ob.pedestrian, rng, 0.0, 0.0, 0.0, path)
    for _ in range(int(rng.integers(1, 3))):
        offset = rng.uniform(-0.6, 0.6)
        a, direction = _along(route, length - rng.uniform(0.0, 3.0))
        b, _ = _along(route, rng.uniform(0.0, 3.0))
        normal = np.array([-direction[1], direction[0]])
        path = Path(np.array([a + normal * offset, b + normal * offset]), float(rng.uniform(0.8, 1.3)))
        path.phase = float(rng.uniform(0, 0.3 * path.length))  # set off from the goal's end, towards the robot
        world.add(ob.pedestrian, rng, 0.0, 0.0, 0.0, path)


def build_scenario(name: str, mode: str, seed: int, speed: float = 1.0) -> NavScenario:
    """The run `seed` of a scenario in a mode; raises ValueError for unknown names or a world in
    which no sub-seed leaves the goal reachable."""
    if name not in LAYOUTS:
        raise ValueError(f"unknown navigation scenario {name!r}; known: {', '.join(LAYOUTS)}")
    if mode not in MODES:
        raise ValueError(f"unknown mode {mode!r}; known: {', '.join(MODES)}")
    if seed < 0:
        raise ValueError(f"seed must be >= 0, got {seed}")
    for attempt in range(ATTEMPTS):
        rng = np.random.default_rng([seed, attempt, sorted(LAYOUTS).index(name)])
        layout = LAYOUTS[name](rng)
        world = build_world(layout.family, int(rng.integers(2**31)), **layout.params)
        length = float(np.linalg.norm(np.diff(layout.route, axis=0), axis=1).sum())
        _add_obstacles(world, layout, rng, length)
        terrain = Terrain.of(world, UGV, around=layout.route)
        if not terrain.reachable(layout.route[0], layout.route[-1], passage=PASSAGE):
            continue
        if mode == "dynamic":
            _add_pedestrians(world, layout.route, rng, length)
        direction = layout.route[1] - layout.route[0]
        return NavScenario(
            name,
            mode,
            seed,
            world,
            layout.route,
            math.atan2(direction[1], direction[0]),
            time_limit=20.0 + 3.0 * length / speed,
            notes={"attempt": attempt, "family": layout.family},
        )
    raise ValueError(f"{name} seed {seed}: no reachable goal in {ATTEMPTS} worlds")
