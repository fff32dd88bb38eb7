"""Walkers and walls kept off voids (cad_train.sim.grounded), on a floor with a void strip whose
edges are known, and in the stair hall recording where a person walked on air."""

import math

import numpy as np
import pytest

from cad_train.sim import objects as ob
from cad_train.sim.generate import SequenceConfig, frame_stream
from cad_train.sim.ground import Ground
from cad_train.sim.grounded import LANE_MARGIN, MIN_LANE, WALL_BELOW, stand_on_the_ground
from cad_train.sim.lidar import SensorEffects
from cad_train.sim.objects import Path
from cad_train.sim.scenarios import build_world
from tests.sim_scenes import empty_world


def _strip_world():
    """Flat floor with no ground for 2 <= y <= 4 (a stairwell's open side, a pond)."""
    ground = Ground.flat(-20, -20, 20, 20)
    ground.void(-20, 2.0, 20, 4.0)
    return empty_world(ground)


def _walker(world, a, b, phase=0.0):
    path = Path(np.array([a, b], np.float64), 1.2, phase)
    return world.add(ob.pedestrian, np.random.default_rng(0), 0.0, 0.0, 0.0, path)


def test_a_walker_crossing_a_void_keeps_to_its_longest_stretch_of_ground():
    world = _strip_world()
    crossing = _walker(world, (5.0, -6.0), (5.0, 10.0), phase=3.0)  # ground for 8 m, void for 2, ground for 6
    beside = _walker(world, (-5.0, -6.0), (-5.0, 1.0))  # never over the void: the same lane
    lane = beside.path
    assert stand_on_the_ground(world) == (1, 0)
    assert beside.path is lane and world.objects == [crossing, beside]
    (x0, y0), (x1, y1) = crossing.path.waypoints
    assert x0 == x1 == 5.0
    assert y0 == pytest.approx(-6.0) and y1 == pytest.approx(2.0 - LANE_MARGIN, abs=0.11)  # short of the edge
    ys = [crossing.pose_at(t)[1] for t in np.arange(0.0, 30.0, 0.1)]
    assert max(ys) < 2.0 and min(ys) >= -6.0 - 1e-9  # it walks back and forth on the ground only
    assert crossing.path.speed == 1.2


def test_a_walker_left_with_too_little_ground_leaves_and_cars_stay():
    world = _strip_world()
    _walker(world, (0.0, 0.8), (0.0, 5.0))  # 1.2 m of ground before the void, 1 m after it
    car = world.add(ob.car, np.random.default_rng(0), 0.0, 0.0, 0.0, Path(np.array([[0.0, -5.0], [0.0, 9.0]]), 5.0))
    assert 1.2 - LANE_MARGIN < MIN_LANE
    assert stand_on_the_ground(world) == (1, 0)
    assert world.objects == [car]  # cars keep to roads the scenes draw: not walkers


def test_a_wall_that_runs_on_over_a_void_goes_down_into_it():
    world = _strip_world()
    wall = world.add(ob.wall_box(0.15, 6.0, 3.0), np.random.default_rng(0), 10.0, 0.0)  # y -6 .. 6
    turned = world.add(ob.wall_box(6.0, 0.15, 3.0), np.random.default_rng(0), -10.0, -1.0, math.pi / 2)
    ground_only = world.add(ob.wall_box(5.0, 0.15, 3.0), np.random.default_rng(0), 0.0, -5.0)
    assert stand_on_the_ground(world) == (0, 2)
    for obj in (wall, turned):
        (box,) = obj.primitives
        assert box.z0 == -WALL_BELOW and box.z1 == 3.0 and max(box.hx, box.hy) == 6.0  # as long as drawn
    assert ground_only.primitives[0].z0 == 0.0


def test_the_stair_halls_walkers_keep_off_its_voids_and_its_walls_go_down_beside_the_gallery():
    """Seed 3's stair hall, as the labeller's check records it: with the fix no walker's return lies
    over ground that is not there (without it, a person walked on air beside the stairs), and the
    side walls still return over the gallery as they did: the rays that pass a walker on their way
    there still end on them."""
    config = SequenceConfig(scenario="stair_hall", seed=3, frames=40, sensor="os1-64", sequence="s")
    world = build_world("stair_hall", 3)
    walls = {o.object_id for o in world.objects if o.name == "wall"}
    walkers = {o.object_id for o in world.objects if o.name == "pedestrian"}
    found = {}
    for fixed in (False, True):
        effects = SensorEffects(walkers_keep_clear=True, objects_on_the_ground=fixed)
        walker_over_void = wall_over_void = 0
        for _, _, _, scan, _, _ in frame_stream(config.model_copy(update={"effects": effects})):
            xyz = scan.world_xyz
            void = np.ones(len(xyz), bool)  # 0.1 m or more inside a void: not a face at its edge
            for dx, dy in ((0, 0), (0.1, 0), (-0.1, 0), (0, 0.1), (0, -0.1)):
                void &= np.isnan(world.ground.height_at(xyz[:, 0] + dx, xyz[:, 1] + dy))
            walker_over_void += int((void & np.isin(scan.object_id, list(walkers))).sum())
            wall_over_void += int((void & np.isin(scan.object_id, list(walls))).sum())
        found[fixed] = walker_over_void, wall_over_void
    assert found[False][0] > 500 and found[True][0] == 0
    assert found[True][1] >= found[False][1] > 100  # more: no walker on air stands in front of them
