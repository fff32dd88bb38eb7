"""Scenario families: procedural worlds with parameters and a seed (same seed, same world).

Each family takes its parameter model and a numpy Generator and returns a World. The ego path
stays on drivable ground; pedestrians, cyclists and cars move on their own paths, some crossing
the ego's.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from pydantic import Field

from cad_train.common.strict import Strict
from cad_train.sim import objects as ob
from cad_train.sim.ground import MATERIAL_IDS, Ground
from cad_train.sim.objects import Path
from cad_train.sim.world import World

# Ground beyond the scene on every side, so no direction's ground truth reaches the world's edge.
MARGIN = 20.0


class FamilyParams(Strict):
    ego_speed: float = Field(1.2, gt=0.0, le=30.0, description="m/s along the ego path")
    pedestrians: int = Field(6, ge=0, le=60)


class StreetParams(FamilyParams):
    length: float = Field(90.0, ge=40.0, le=200.0)
    road_half_width: float = Field(3.5, ge=2.5, le=8.0)
    sidewalk_width: float = Field(4.0, ge=2.0, le=8.0)
    curb_height: tuple[float, float] = (0.11, 0.17)
    sidewalk_cross_slope: float = Field(
        0.0, ge=0.0, le=0.08, description="the sidewalks rise away from the road by this much per metre (drainage)"
    )
    hedges: float = Field(
        0.0, ge=0.0, le=1.0, description="share of the sidewalks' outer edge lined by hedges and shrub beds (drawn "
        "after everything else: 0 draws nothing)",
    )  # fmt: skip
    ego_on: str = Field("sidewalk", pattern="^(sidewalk|road)$")
    parked_cars: int = Field(6, ge=0, le=40)
    moving_cars: int = Field(2, ge=0, le=20)
    cyclists: int = Field(2, ge=0, le=20)
    ego_lane_offset: float | None = Field(
        None,
        ge=1.0,
        le=8.0,
        description="m from the road's edge to the ego's track when on the road; "
        "None: the road's middle lane (clear_ego_track) or half way (v1)",
    )
    clear_ego_track: bool = Field(
        False, description="keep traffic and walkers off the ego's track (off: the v1 sets, where some pass through it)"
    )


class CanalParams(FamilyParams):
    length: float = Field(80.0, ge=40.0, le=200.0)
    canal_width: float = Field(6.0, ge=2.0, le=20.0)
    water_depth: float = Field(1.2, ge=0.3, le=5.0)
    stair_rise: float = Field(0.16, ge=0.1, le=0.25)


class ParkParams(FamilyParams):
    size: float = Field(70.0, ge=40.0, le=150.0)
    hill_amplitude: float = Field(0.3, ge=0.0, le=0.8)
    trees: int = Field(25, ge=0, le=200)
    cyclists: int = Field(2, ge=0, le=20)


class TrailParams(FamilyParams):
    ego_speed: float = Field(1.0, gt=0.0, le=5.0)
    size: float = Field(70.0, ge=40.0, le=150.0)
    paved: bool = Field(False, description="a campus path through mown lawns instead of a dirt trail in a field")
    hill_amplitude: float = Field(0.6, ge=0.0, le=1.5, description="m; slopes stay drivable")
    bushes: int = Field(30, ge=0, le=200)
    trees: int = Field(15, ge=0, le=200)
    rocks: int = Field(15, ge=0, le=200)
    puddles: int = Field(4, ge=0, le=30)
    ditch_depth: float = Field(0.5, ge=0.1, le=2.0)


class ParkingLotParams(FamilyParams):
    size: float = Field(70.0, ge=50.0, le=150.0)
    rows: int = Field(4, ge=1, le=8, description="double rows of stalls")
    occupancy: float = Field(0.7, ge=0.0, le=1.0)
    moving_cars: int = Field(2, ge=0, le=10)
    curb_height: tuple[float, float] = (0.12, 0.18)


class CorridorParams(FamilyParams):
    ego_speed: float = Field(0.8, gt=0.0, le=3.0)
    length: float = Field(40.0, ge=15.0, le=100.0)
    half_width: float = Field(1.6, ge=1.0, le=4.0)
    furniture: int = Field(20, ge=0, le=200)


class StairHallParams(FamilyParams):
    ego_speed: float = Field(0.8, gt=0.0, le=3.0)
    size: float = Field(24.0, ge=16.0, le=60.0)
    stair_rise: float = Field(0.17, ge=0.1, le=0.25)
    columns: int = Field(8, ge=0, le=40)


class LoadingDockParams(FamilyParams):
    ego_speed: float = Field(0.8, gt=0.0, le=3.0)
    length: float = Field(40.0, ge=24.0, le=100.0, description="m of dock face")
    dock_height: tuple[float, float] = (0.9, 1.4)  # m from the dock floor down to the truck yard
    truck_share: float = Field(0.4, ge=0.0, le=1.0, description="of the dock doors with a trailer backed up")
    racks: int = Field(3, ge=0, le=8, description="rows of pallet racking behind the staging lane")
    pallets: int = Field(14, ge=0, le=80, description="pallets on the floor, loaded or empty")
    forklifts: int = Field(2, ge=0, le=10)


def _walker(world, rng, a, b, factory=ob.pedestrian, speed=(0.9, 1.6)):
    """An object walking back and forth between a and b, starting somewhere along the way."""
    path = Path(np.array([a, b], np.float64), float(rng.uniform(*speed)))
    path.phase = float(rng.uniform(0, 2 * path.length))
    return world.add(factory, rng, 0.0, 0.0, 0.0, path)


def street(p: StreetParams, rng: np.random.Generator) -> World:
    """A road between curbed sidewalks with curb cuts; front yards and buildings; lamps, trees and
    street furniture; parked and moving cars, cyclists, pedestrians. The draws keep one order."""
    half, road, walk = p.length / 2, p.road_half_width, p.sidewalk_width
    edge = road + walk
    size = _StreetSize(half, road, edge)
    g = _street_ground(p, rng, size)
    # On the road the ego keeps a lane beside the parked cars (at +-(road - 1.1)), clear of them.
    if p.ego_on == "sidewalk":
        ego_y = road + walk / 2
    elif p.ego_lane_offset is not None:
        ego_y = min(-road + p.ego_lane_offset, road - 1.0)
    else:
        ego_y = min(-road + 4.0, 0.5) if p.clear_ego_track else -road / 2
    world = World("street", g, Path(np.array([[-half + 5, ego_y], [half - 5, ego_y]]), p.ego_speed))
    _street_sides(world, rng, size)
    _street_traffic(world, p, rng, size, ego_y)
    if p.hedges > 0:
        _street_hedges(world, rng, size, p.hedges)
    return world


class _StreetSize(NamedTuple):
    half: float  # half the street's length (m)
    road: float  # half the road's width
    edge: float  # the sidewalks' outer edge from the centre line


def _street_ground(p: StreetParams, rng: np.random.Generator, size: _StreetSize) -> Ground:
    """The crowned road, the sidewalks a curb above it (rising away from it by their cross slope)
    with drivable curb cuts, terrain behind."""
    half, road, edge = size
    curb = float(rng.uniform(*p.curb_height))
    slope = p.sidewalk_cross_slope
    outer = curb + slope * (edge - road)  # the sidewalks' outer edge, where the terrain starts
    g = Ground.flat(-half - MARGIN, -edge - MARGIN, half + MARGIN, edge + MARGIN, material="terrain", height=outer)
    g.fill(-half - MARGIN, -road, half + MARGIN, road, 0.0, "road")
    for sign in (1, -1):
        lo, hi = sorted((sign * road, sign * edge))
        if slope > 0:
            g.ramp(-half - MARGIN, lo, half + MARGIN, hi, *((curb, outer) if sign > 0 else (outer, curb)), axis="y",
                   material="sidewalk")  # fmt: skip
        else:
            g.fill(-half - MARGIN, lo, half + MARGIN, hi, curb, "sidewalk")
        top = curb + slope * 1.5  # the cut meets the sidewalk where it ends
        for cx in rng.uniform(-half + 10, half - 10, 2):  # curb cuts: drivable ramps down to the road
            ramp_lo, ramp_hi = (road, road + 1.5) if sign > 0 else (-road - 1.5, -road)
            g.ramp(
                cx - 1.0,
                ramp_lo,
                cx + 1.0,
                ramp_hi,
                *((0.0, top) if sign > 0 else (top, 0.0)),
                axis="y",
                material="sidewalk",
            )
    rows, cols = g._cells(-half - MARGIN, -road, half + MARGIN, road)
    _, ys = g.cell_centres(rows, cols)
    g.surface[rows, cols] = 0.06 * (1 - (ys / road) ** 2)  # the road's crown
    g.roughen(rng)
    return g


def _street_sides(world: World, rng: np.random.Generator, size: _StreetSize) -> None:
    """Both sides: buildings behind front yards, lamp posts, trees, and poles, signs, bollards,
    barriers and benches on the sidewalk."""
    half, road, edge = size
    for sign in (1, -1):
        x = -half - MARGIN
        while x < half + MARGIN:  # buildings set back behind front yards, with gaps between them
            w, setback, depth = rng.uniform(8, 20), rng.uniform(2.0, 12.0), rng.uniform(5, 8)
            if rng.random() < 0.65:
                world.add(
                    ob.wall_box(w / 2, depth / 2, rng.uniform(5, 15)),
                    rng,
                    x + w / 2,
                    sign * (edge + setback + depth / 2),
                )
                for _ in range(int(setback // 3)):
                    world.add(
                        rng.choice([ob.bush, ob.bush, ob.tree]),
                        rng,
                        x + rng.uniform(0, w),
                        sign * (edge + rng.uniform(0.8, setback - 0.5)),
                    )
            x += w + rng.uniform(0, 8)
        for x in np.arange(-half + rng.uniform(0, 15), half, rng.uniform(12, 18)):
            world.add(ob.lamp_post, rng, x, sign * (road + 0.5), math.pi / 2 * (1 - sign))
        for x in np.arange(-half + rng.uniform(0, 10), half, rng.uniform(8, 14)):
            world.add(ob.tree, rng, x, sign * (edge - 0.8))
        for factory in rng.choice([ob.pole, ob.sign, ob.bollard, ob.bollard, ob.barrier, ob.bench], 6):
            world.add(
                factory,
                rng,
                rng.uniform(-half + 5, half - 5),
                sign * rng.uniform(road + 0.4, edge - 0.4),
                rng.uniform(-math.pi, math.pi) if factory is not ob.barrier else 0.0,
            )


def _street_hedges(world: World, rng: np.random.Generator, size: _StreetSize, share: float) -> None:
    """Hedges and shrub beds on the terrain along the sidewalks' outer edge, 0.6-2 m high and
    0.5-1.6 m deep, half of them bare for their lowest 0.1-0.35 m, in runs of 3-15 m with gaps;
    about `share` of the edge. Front yards are at least 2 m deep, so they stop short of buildings."""
    half, _, edge = size
    for sign in (1, -1):
        x = -half - MARGIN
        while x < half + MARGIN:
            length, gap = rng.uniform(3.0, 15.0), rng.uniform(0.5, 5.0)
            if rng.random() < share * (length + gap) / length:
                depth = rng.uniform(0.5, 1.6)
                bottom = rng.uniform(0.1, 0.35) if rng.random() < 0.5 else 0.0
                shape = ob.hedge(length, depth, bottom, rng.uniform(0.6, 2.0))
                world.add(shape, rng, x + length / 2, sign * (edge + 0.1 + depth / 2))
            x += length + gap


def _street_traffic(world: World, p: StreetParams, rng: np.random.Generator, size: _StreetSize, ego_y: float) -> None:
    """Parked and moving cars, cyclists and pedestrians (a third of them crossing)."""
    half, road, edge = size

    # With clear_ego_track nothing drives or walks along the ego's own track (it would pass through
    # the ego); without, the v1 draws are kept as they were.
    def clear_of_ego(y: float, gap: float) -> bool:
        return not p.clear_ego_track or abs(y - ego_y) >= gap

    parked_sides = [sign for sign in (1, -1) if clear_of_ego(sign * (road - 1.1), 2.6)]
    for _ in range(p.parked_cars if parked_sides else 0):
        sign = rng.choice(parked_sides)
        world.add(ob.car, rng, rng.uniform(-half + 5, half - 5), sign * (road - 1.1), 0.0 if sign < 0 else math.pi)
    lanes = [-road / 2.2, road / 2.2]
    if p.clear_ego_track:
        lanes = [y for y in (*lanes, ego_y + 3.5, ego_y - 3.5) if abs(y) <= road - 1.2 and clear_of_ego(y, 3.0)]
    for _ in range(p.moving_cars if lanes else 0):
        y = float(rng.choice(lanes))
        _walker(world, rng, (-half, y), (half, y), ob.car, speed=(4.0, 9.0))
    bike_lanes = [y for y in (-road / 1.6, road / 1.6) if clear_of_ego(y, 1.8)]
    for _ in range(p.cyclists if bike_lanes else 0):
        y = float(rng.choice(bike_lanes))
        _walker(world, rng, (-half, y), (half, y), ob.cyclist, speed=(2.5, 5.5))
    for k in range(p.pedestrians):
        if k % 3 == 2:  # crossing the road, and the ego's path on its way
            x = float(rng.uniform(-half + 10, half - 10))
            _walker(world, rng, (x, -edge + 0.5), (x, edge - 0.5))
        else:
            y = float(rng.choice([-1, 1]) * rng.uniform(road + 0.6, edge - 0.6))
            if clear_of_ego(y, 1.0):
                _walker(world, rng, (-half + 3, y), (half - 3, y))


def canal(p: CanalParams, rng: np.random.Generator) -> World:
    half, width = p.length / 2, p.canal_width
    g = Ground.flat(-half - MARGIN, -22, half + MARGIN, 4 + width + MARGIN, material="sidewalk")
    g.void(-half - MARGIN, 4, half + MARGIN, 4 + width, floor=-p.water_depth)  # water, no railing
    g.fill(-half - MARGIN, 4 + width, half + MARGIN, 4 + width + MARGIN, 0.0, "terrain")
    bridge_x = float(rng.uniform(-half / 2, half / 2))
    g.fill(bridge_x - 1.5, 4, bridge_x + 1.5, 4 + width, 0.0, "other-ground")  # a bridge with open edges
    g.roughen(rng)
    lower = -10 * p.stair_rise
    g.fill(-half - MARGIN, -22, half + MARGIN, -9, lower, "terrain")  # a lower terrace behind a drop
    stair_x = float(rng.uniform(-half / 2, half / 2))
    g.stairs(stair_x - 1.5, -9, stair_x + 1.5, -4, lower, p.stair_rise, 0.5, axis="y")  # down to the terrace
    world = World("canal", g, Path(np.array([[-half + 5, 1.5], [half - 5, 2.0]]), p.ego_speed))
    for x in np.arange(-half + rng.uniform(0, 8), half, rng.uniform(8, 14)):
        world.add(rng.choice([ob.tree, ob.bench, ob.lamp_post]), rng, x, -2.8)
    for _ in range(8):
        world.add(
            rng.choice([ob.bollard, ob.pole, ob.sign]), rng, rng.uniform(-half + 3, half - 3), rng.uniform(-3.5, 3.5)
        )
    for x in np.arange(-half, half, rng.uniform(10, 20)):
        world.add(ob.wall_box(rng.uniform(3, 8), 2, rng.uniform(4, 10)), rng, x, 9 + width)
    for k in range(p.pedestrians):
        if k == 0:
            _walker(world, rng, (bridge_x, -3), (bridge_x, 6 + width))  # over the bridge
        else:
            y = float(rng.uniform(-3.5, 3.5))
            _walker(world, rng, (-half + 3, y), (half - 3, y))
    return world


def park(p: ParkParams, rng: np.random.Generator) -> World:
    half = p.size / 2
    g = Ground.flat(-half - MARGIN, -half - MARGIN, half + MARGIN, half + MARGIN, material="terrain")
    rows, cols = g._cells(-half - MARGIN, -half - MARGIN, half + MARGIN, half + MARGIN)
    xs, ys = g.cell_centres(rows, cols)
    phase = rng.uniform(0, 2 * np.pi, 2)
    g.surface[:] = p.hill_amplitude * np.sin(xs / 9.0 + phase[0]) * np.cos(ys / 11.0 + phase[1])  # slopes <= ~5%
    path_y = float(rng.uniform(-5, 5))
    path_rows, path_cols = g._cells(-half - MARGIN, path_y - 1.5, half + MARGIN, path_y + 1.5)
    g.material[path_rows, path_cols] = MATERIAL_IDS["sidewalk"]
    pond_x, pond_y = rng.uniform(-half / 2, half / 2), path_y + rng.choice([-1, 1]) * rng.uniform(8, 14)
    pond = ((xs - pond_x) / 8.0) ** 2 + ((ys - pond_y) / 5.0) ** 2 < 1.0
    g.surface[pond] = np.nan
    g.void_floor[pond] = np.nanmin(g.surface) - 0.4
    ditch_x = float(rng.uniform(-half / 2, half / 2))
    ditch_rows, ditch_cols = g._cells(ditch_x - 0.6, -half - MARGIN, ditch_x + 0.6, half + MARGIN)
    g.surface[ditch_rows, ditch_cols] -= 0.45  # a ditch across the park
    bridge_rows, bridge_cols = g._cells(ditch_x - 0.6, path_y - 1.5, ditch_x + 0.6, path_y + 1.5)
    g.surface[bridge_rows, bridge_cols] += 0.45  # ...with a culvert under the path
    g.roughen(rng, 0.015)
    world = World("park", g, Path(np.array([[-half + 5, path_y], [half - 5, path_y]]), p.ego_speed))
    for _ in range(p.trees):
        x, y = rng.uniform(-half + 2, half - 2), rng.uniform(-half + 2, half - 2)
        if abs(y - path_y) > 2.5 and not (((x - pond_x) / 9.0) ** 2 + ((y - pond_y) / 6.0) ** 2 < 1):
            world.add(rng.choice([ob.tree, ob.tree, ob.bush]), rng, x, y)
    for x in rng.uniform(-half + 5, half - 5, 5):
        world.add(rng.choice([ob.bench, ob.lamp_post, ob.sign, ob.bollard]), rng, x, path_y + rng.choice([-2.2, 2.2]))
    for k in range(p.pedestrians):
        y = path_y + rng.uniform(-1.2, 1.2)
        if k % 3 == 2:
            x = float(rng.uniform(-half / 2, half / 2))
            _walker(world, rng, (x, path_y - 10), (x, path_y + 10))
        else:
            _walker(world, rng, (-half + 3, y), (half - 3, y))
    for _ in range(p.cyclists):
        y = path_y + rng.uniform(-1, 1)
        _walker(world, rng, (-half + 3, y), (half - 3, y), ob.cyclist, speed=(2.5, 5.0))
    return world


def trail(p: TrailParams, rng: np.random.Generator) -> World:
    """Off-road (or campus): a winding trail through grass a robot may drive on, over hills, past
    bushes, trees and rocks that block, a ditch beside it and puddles on it."""
    half = p.size / 2
    g = Ground.flat(-half - MARGIN, -half - MARGIN, half + MARGIN, half + MARGIN, material="grass")
    rows, cols = g._cells(-half - MARGIN, -half - MARGIN, half + MARGIN, half + MARGIN)
    xs, ys = g.cell_centres(rows, cols)
    phase = rng.uniform(0, 2 * np.pi, 3)
    amplitude = p.hill_amplitude * (0.3 if p.paved else 1.0)
    g.surface[:] = amplitude * np.sin(xs / 13.0 + phase[0]) * np.cos(ys / 17.0 + phase[1])  # slopes <= ~6%
    bend, period = float(rng.uniform(2, 6)), float(rng.uniform(25, 45))
    centre = bend * np.sin(xs / period * 2 * np.pi + phase[2])  # the trail's y at every x
    width = 1.5 if p.paved else float(rng.uniform(1.0, 1.8))
    on_trail = np.abs(ys - centre) < width
    g.material[on_trail] = MATERIAL_IDS["sidewalk" if p.paved else "other-ground"]
    ditch_side = float(rng.choice([-1, 1]))
    ditch = np.abs(ys - centre - ditch_side * rng.uniform(4, 7)) < 0.6
    g.surface[ditch] -= p.ditch_depth
    g.roughen(rng, 0.01 if p.paved else 0.03)
    xs_path = np.linspace(-half + 5, half - 5, 40)
    ys_path = bend * np.sin(xs_path / period * 2 * np.pi + phase[2])
    world = World("trail", g, Path(np.column_stack([xs_path, ys_path]), p.ego_speed))

    def trail_y(x: float) -> float:
        return float(bend * np.sin(x / period * 2 * np.pi + phase[2]))

    for _ in range(p.puddles):  # shallow water on the trail: drivable, but it returns little light
        x = float(rng.uniform(-half + 5, half - 5))
        px, py = g._cells(x - 0.8, trail_y(x) - 0.6, x + 0.8, trail_y(x) + 0.6)
        g.material[px, py] = MATERIAL_IDS["puddle"]
    for factory, count, gap in ((ob.bush, p.bushes, 2.2), (ob.tree, p.trees, 3.0), (ob.rock, p.rocks, 1.6)):
        for _ in range(count):
            x, y = rng.uniform(-half + 2, half - 2), rng.uniform(-half + 2, half - 2)
            if abs(y - trail_y(x)) > width + gap:
                world.add(factory, rng, x, y, float(rng.uniform(-math.pi, math.pi)))
    if p.paved:
        for x in rng.uniform(-half + 5, half - 5, 6):
            side = float(rng.choice([-1, 1]))
            world.add(
                rng.choice([ob.bench, ob.lamp_post, ob.bollard, ob.sign]), rng, x, trail_y(x) + side * (width + 0.7)
            )
    for k in range(p.pedestrians):
        x0 = float(rng.uniform(-half + 3, half - 3))
        if k % 2:  # walking along the trail, towards and away from the robot
            _walker(world, rng, (x0, trail_y(x0) + 0.5), (-x0, trail_y(-x0) + 0.5))
        else:  # crossing the field
            _walker(world, rng, (x0, -half + 5), (x0 + rng.uniform(-5, 5), half - 5))
    return world


def parking_lot(p: ParkingLotParams, rng: np.random.Generator) -> World:
    """Rows of stalls on asphalt with curbed planting islands at the row ends, light poles, people
    walking between the cars, cars looking for a stall; the robot drives along the middle aisle."""
    half, stall_w, stall_d, aisle = p.size / 2, 2.6, 5.0, 7.0
    curb = float(rng.uniform(*p.curb_height))
    g = Ground.flat(-half - MARGIN, -half - MARGIN, half + MARGIN, half + MARGIN, material="parking")
    pitch = 2 * stall_d + aisle  # a double row and the aisle beside it
    row_ys = (np.arange(p.rows) - (p.rows - 1) / 2) * pitch
    middle = int(np.argmin(np.abs(row_ys)))
    ego_y = float(row_ys[middle] + stall_d + aisle / 2)
    length = half - 8
    world = World("parking_lot", g, Path(np.array([[-length + 3, ego_y], [length - 3, ego_y]]), p.ego_speed))
    for y in row_ys:
        for end in (-length, length):  # islands: curbed, with a tree, at both ends of each double row
            g.fill(end - 2.0, y - stall_d, end + 2.0, y + stall_d, curb, "terrain")
            world.add(ob.tree, rng, end, y)
        for x in np.arange(-length + 2.0 + stall_w / 2, length - 2.0, stall_w):
            for side in (-1, 1):
                if rng.random() < p.occupancy:
                    world.add(ob.car, rng, float(x), float(y + side * stall_d / 2), math.pi / 2 * side)
        for x in np.arange(-length + 10, length - 5, 20):
            world.add(ob.lamp_post, rng, float(x), float(y), 0.0)
    g.roughen(rng, 0.008)
    lanes = [float(y + stall_d + aisle / 2) for y in row_ys if abs(y + stall_d + aisle / 2 - ego_y) > 3]
    for _ in range(p.moving_cars if lanes else 0):
        y = float(rng.choice(lanes))
        _walker(world, rng, (-length, y), (length, y), ob.car, speed=(1.5, 4.0))
    for k in range(p.pedestrians):
        x = float(rng.uniform(-length + 5, length - 5))
        if k % 2:  # across the aisles, between the parked cars
            _walker(world, rng, (x, -half + 5), (x + rng.uniform(-3, 3), half - 5))
        else:  # along the robot's aisle, beside its track
            y = ego_y + float(rng.choice([-1, 1])) * rng.uniform(1.5, 3.0)
            _walker(world, rng, (-length + 3, y), (length - 3, y))
    return world


def indoor_corridor(p: CorridorParams, rng: np.random.Generator) -> World:
    half, w = p.length / 2, p.half_width
    g = Ground.flat(-half - MARGIN, -w - MARGIN, half + MARGIN, w + MARGIN, material="floor")
    world = World("indoor_corridor", g, Path(np.array([[-half + 2, 0.0], [half - 2, 0.3]]), p.ego_speed))
    for sign in (1, -1):  # corridor walls with doors, rooms behind
        x = -half - 2
        while x < half + 2:
            seg = rng.uniform(3, 7)
            world.add(ob.wall_box(seg / 2, 0.1, 2.8), rng, x + seg / 2, sign * (w + 0.1))
            x += seg + 1.0  # a door
        world.add(ob.wall_box(half + 2, 0.1, 2.8), rng, 0, sign * (w + 7.8))
    world.add(ob.wall_box(0.1, w + 8, 2.8), rng, -half - 1.9, 0)
    world.add(ob.wall_box(0.1, w + 8, 2.8), rng, half + 1.9, 0)
    ceiling = world.add(ob.wall_box(half + 2, w + 8, 0.2, ob.BUILDING), rng, 0, 0)
    ceiling.primitives = [ob.Primitive("box", 0, 0, 2.8, 3.0, ob.BUILDING, hx=half + 2, hy=w + 8)]
    for _ in range(p.furniture):
        side = rng.choice([1, -1])
        world.add(
            rng.choice([ob.table, ob.chair, ob.chair, ob.shelf]),
            rng,
            rng.uniform(-half, half),
            side * rng.uniform(w + 1.0, w + 7.0),
            rng.uniform(-math.pi, math.pi),
        )
    for _ in range(max(1, p.furniture // 8)):  # a few things in the corridor itself
        world.add(
            rng.choice([ob.chair, ob.column]), rng, rng.uniform(-half + 4, half - 4), rng.choice([1, -1]) * (w - 0.4)
        )
    for k in range(p.pedestrians):
        if k % 3 == 2:  # stepping out of a room across the corridor
            x = float(rng.uniform(-half + 3, half - 3))
            _walker(world, rng, (x, -w - 3), (x, w + 3))
        else:
            y = float(rng.uniform(-w + 0.4, w - 0.4))
            _walker(world, rng, (-half, y), (half, y), speed=(0.7, 1.4))
    return world


def stair_hall(p: StairHallParams, rng: np.random.Generator) -> World:
    half = p.size / 2
    g = Ground.flat(-half - MARGIN, -half - MARGIN, half + MARGIN, half + MARGIN, material="floor")
    steps = 12
    run = 0.28
    g.stairs(1.0, -1.2, 1.0 + steps * run, 1.2, 0.0, -p.stair_rise, run, axis="x", material="floor")  # stair down
    g.fill(1.0 + steps * run, -1.2, 1.0 + steps * run + 2.0, 1.2, -steps * p.stair_rise, "floor")  # landing
    g.void(1.0, 1.2, 1.0 + steps * run + 2.0, 2.0, floor=-np.inf)  # open stairwell sides, no railing
    g.void(1.0, -2.0, 1.0 + steps * run + 2.0, -1.2, floor=-np.inf)
    g.void(-half - MARGIN, half - 4, half + MARGIN, half + MARGIN, floor=-np.inf)  # a gallery over a lower hall
    world = World(
        "stair_hall", g, Path(np.array([[-half + 2, -4.0], [-1.5, -3.0], [-1.5, 4.0], [half - 3, 4.5]]), p.ego_speed)
    )
    world.add(ob.wall_box(half + 1, 0.15, 4.0), rng, 0, -(half + 0.85))  # the gallery side stays open
    for sign in (1, -1):
        world.add(ob.wall_box(0.15, half + 1, 4.0), rng, sign * (half + 0.85), 0)
    for _ in range(p.columns):
        x, y = rng.uniform(-half + 2, half - 2), rng.uniform(-half + 2, half - 6)
        if not (-0.5 < x < 7 and -3 < y < 3):
            world.add(ob.column, rng, x, y)
    for _ in range(4):
        world.add(
            rng.choice([ob.bench, ob.bollard, ob.shelf]),
            rng,
            rng.uniform(-half + 2, -2),
            rng.uniform(-half + 2, half - 6),
        )
    for _ in range(p.pedestrians):
        a = (float(rng.uniform(-half + 2, half - 2)), float(rng.uniform(-half + 2, -3)))
        b = (float(rng.uniform(-half + 2, half - 2)), float(rng.uniform(3, half - 6)))
        _walker(world, rng, a, b, speed=(0.7, 1.4))
    return world


def loading_dock(p: LoadingDockParams, rng: np.random.Generator) -> World:
    """A warehouse's loading dock: the dock floor ends at an edge 0.9-1.4 m above the truck yard, with
    trailers backed up to some of its doors (a wall 0.15 m past the edge) and open doors elsewhere
    (no railing); a staging lane along the edge with pallets, loaded or empty (a 0.15 m
    deck); pallet racks behind it whose first beam hangs 1.5-1.8 m up on thin uprights; forklifts
    and people crossing. The robot drives along the staging lane, 2-4 m from the edge: the family
    the training worlds have none of (the auto-label study of an unseen scene family)."""
    half, depth = p.length / 2, 14.0  # the dock floor runs from y = -depth to the edge at y = 0
    drop = float(rng.uniform(*p.dock_height))
    g = Ground.flat(-half - MARGIN, -depth - MARGIN, half + MARGIN, 12 + MARGIN, material="floor")
    g.fill(-half - MARGIN, 0.0, half + MARGIN, 12 + MARGIN, -drop, "road")  # the truck yard
    g.roughen(rng, 0.004)
    lane = -float(rng.uniform(2.0, 4.0))
    world = World("loading_dock", g, Path(np.array([[-half + 3, lane], [half - 3, lane + 0.3]]), p.ego_speed))
    world.add(ob.wall_box(half + 2, 0.15, 6.0), rng, 0, -depth - 0.15)  # the back wall
    for sign in (1, -1):
        world.add(ob.wall_box(0.15, depth / 2, 6.0), rng, sign * (half + 1.5), -depth / 2)
    for x in np.arange(-half + 2.5, half - 1.5, 4.0):  # dock doors 4 m apart
        if rng.random() < p.truck_share:  # a trailer backed up to the bumpers, 4 m tall from the yard
            world.add(ob.wall_box(1.25, 6.5, 4.0, ob.CAR), rng, float(x), 6.65)
        else:
            world.add(ob.bollard, rng, float(x) + 1.6, -0.3)  # a bumper post between doors
    for k in range(p.racks):  # uprights every 2.7 m, beams from 1.5-1.8 m up
        y = -depth + 1.5 + 2.6 * k
        if y > lane - 3.0:
            break
        world.add(_rack(p.length - 6, float(rng.uniform(1.5, 1.8))), rng, 0.0, y)
    for _ in range(p.pallets):
        x, y = float(rng.uniform(-half + 2, half - 2)), float(rng.uniform(lane - 2.5, -0.6))
        if abs(y - lane) > 0.9:  # beside the robot's lane, not on it
            world.add(ob.pallet, rng, x, y, float(rng.choice([0.0, math.pi / 2])))
    for _ in range(p.forklifts):
        y = lane + float(rng.choice([-1, 1])) * rng.uniform(1.4, 2.0)
        _walker(world, rng, (-half + 3, y), (half - 3, y), ob.forklift, speed=(0.8, 2.0))
    for k in range(p.pedestrians):
        x = float(rng.uniform(-half + 3, half - 3))
        if k % 2:
            _walker(world, rng, (x, -depth + 1), (x + rng.uniform(-2, 2), -0.8))
        else:
            y = lane + float(rng.choice([-1, 1])) * rng.uniform(1.0, 2.5)
            _walker(world, rng, (-half + 3, y), (half - 3, y), speed=(0.7, 1.4))
    return world


def _rack(length: float, beam: float):
    """A row of pallet racking along x: thin uprights 2.7 m apart at its two faces (1.1 m deep) and
    beams at `beam` m and 1.5 m above it, with loads on the upper levels only."""

    def make(rng):
        prims = []
        for x in np.arange(-length / 2, length / 2 + 0.01, 2.7):
            for face in (-0.55, 0.55):
                prims.append(ob.Primitive("box", float(x), face, 0.0, 4.5, ob.POLE, hx=0.04, hy=0.04))
        for level in (beam, beam + 1.5):
            for face in (-0.55, 0.55):
                prims.append(ob.Primitive("box", 0.0, face, level, level + 0.12, ob.OTHER_STRUCTURE, hx=length / 2,
                                          hy=0.04))  # fmt: skip
            load = ob.Primitive("box", 0.0, 0.0, level + 0.12, level + 1.2, ob.OTHER_OBJECT, hx=length / 2, hy=0.5)
            prims.append(load)
        return "rack", prims, float(rng.uniform(0.3, 0.6)), True, 0.0

    return make


FAMILIES: dict[str, tuple[type[FamilyParams], Callable[..., World]]] = {
    "street": (StreetParams, street),
    "canal": (CanalParams, canal),
    "park": (ParkParams, park),
    "indoor_corridor": (CorridorParams, indoor_corridor),
    "stair_hall": (StairHallParams, stair_hall),
    "trail": (TrailParams, trail),
    "parking_lot": (ParkingLotParams, parking_lot),
    "loading_dock": (LoadingDockParams, loading_dock),
}


def build_world(family: str, seed: int, **params) -> World:
    """The world of a scenario family for a seed; raises ValueError for unknown names or bad params."""
    if family not in FAMILIES:
        raise ValueError(f"unknown scenario {family!r}; known: {', '.join(sorted(FAMILIES))}")
    model, make = FAMILIES[family]
    return make(model(**params), np.random.default_rng(seed))
