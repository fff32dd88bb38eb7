"""Objects dropped on the ego's way ahead (cad_train.sim.path_objects): placed where the exact truth
finds them the first border ahead, clear of every pose, and absent where a wall or a drop comes first."""

import math

import numpy as np

from cad_train.common.profiles import UGV
from cad_train.sim import objects as ob
from cad_train.sim.draw import drawn_world
from cad_train.sim.generate import SequenceConfig, frame_stream
from cad_train.sim.ground import Ground
from cad_train.sim.ground_truth import accessible_depth
from cad_train.sim.lidar import SensorEffects
from cad_train.sim.objects import SceneObject
from cad_train.sim.path_objects import AHEAD, CLEARANCE, INSIDE, clear_the_way, drop_on_path, footprint_distance
from cad_train.training.long_run.stream import StreamSpec
from tests.sim_scenes import GRID, box, cylinder, empty_world, shape


def _poses(world, steps=6):
    return [world.ego_pose(0.1 * k, UGV.sensor_height) for k in range(steps)]


def test_footprint_distance_of_a_turned_box_and_a_cylinder():
    obj = SceneObject(1, "x", [ob._box(0, 0, 0.5, 0.1, 0, 1, 50), ob._cyl(2.0, 0, 0.2, 0, 1, 50)], 0.3,
                      x=1.0, y=1.0, yaw=math.pi / 2)  # fmt: skip
    # turned a quarter: the box spans y 0.5..1.5 at x 0.9..1.1; the cylinder sits at (1, 3)
    assert math.isclose(footprint_distance(obj, 3.0, 1.0), 1.9)
    assert math.isclose(footprint_distance(obj, 1.0, 0.0), 0.5)
    assert math.isclose(footprint_distance(obj, 1.0, 3.5), 0.3)
    assert footprint_distance(obj, 1.0, 1.2) == 0.0


def test_dropped_objects_are_the_first_border_ahead_and_clear_of_the_ego():
    placed_any = 0
    for seed in range(12):
        world = empty_world()
        poses = _poses(world)
        n = drop_on_path(world, poses, 0.5, UGV, GRID.radius, np.random.default_rng(seed))
        assert 0 <= n <= 3 and len(world.objects) == n
        placed_any += n > 0
        last = poses[-1]
        for obj in world.objects:
            assert all(footprint_distance(obj, p[0, 3], p[1, 3]) >= CLEARANCE for p in poses)
            assert obj.x > last[0, 3] and abs(obj.y) <= 0.8 + 1e-9  # ahead, beside the heading by 0.8 m at most
            if obj.name == "barrier":
                assert math.isclose(obj.yaw, 0.0)  # its bar across the way
        if n:
            first = min(world.objects, key=lambda o: footprint_distance(o, last[0, 3], last[1, 3]))
            near = footprint_distance(first, last[0, 3], last[1, 3])
            assert AHEAD[0] - 0.05 <= near <= AHEAD[1] + 0.8
            towards = math.atan2(first.y - last[1, 3], first.x - last[0, 3])
            depth, _ = accessible_depth(world.ground, world.primitives_at(0.5), last, np.array([towards]), UGV, 15.0)
            assert near - 0.1 <= depth[0] <= near + 2.0  # the truth stops at it
    assert placed_any >= 10


def test_nothing_is_dropped_behind_a_wall_or_over_a_drop():
    walled = empty_world()
    walled.add(shape(box(0.1, 5.0, 0.0, 2.0)), np.random.default_rng(0), 1.0, 0.0)  # a wall 0.5 m past the end
    poses = _poses(walled)
    assert drop_on_path(walled, poses, 0.5, UGV, 15.0, np.random.default_rng(1)) == 0
    assert len(walled.objects) == 1
    # a bottomless drop 0.4 m past the end, nearer than any object's near side may be
    ground = Ground.flat(-40.0, -40.0, 40.0, 40.0, material="floor")
    ground.void(0.9, -40.0, 40.0, 40.0, floor=-np.inf)
    for seed in range(6):
        cliff = empty_world(ground)
        assert drop_on_path(cliff, _poses(cliff), 0.5, UGV, 15.0, np.random.default_rng(seed)) == 0


def test_an_object_the_ego_drives_through_leaves_and_one_beside_or_above_it_stays():
    """The ego drives from the origin to 0.5 m along +x: a bollard on the way leaves; one 0.3 m
    beside the way, a canopy above the vehicle and a walker on the way stay."""
    world, rng = empty_world(), np.random.default_rng(0)
    on_the_way = world.add(shape(cylinder(0.1, 0.0, 0.8)), rng, 0.4, 0.05)
    beside = world.add(shape(cylinder(0.1, 0.0, 0.8)), rng, 0.3, INSIDE + 0.15)  # its edge 0.3 m from the way
    canopy = world.add(shape(box(2.0, 2.0, UGV.vehicle_height + 0.2, UGV.vehicle_height + 0.3)), rng, 0.0, 0.0)
    walker = world.add(ob.pedestrian, rng, 0.2, 0.0)
    walker.path = ob.Path(np.array([[0.2, -3.0], [0.2, 3.0]]), 1.0)
    assert clear_the_way(world, _poses(world), UGV.vehicle_height) == 1
    assert on_the_way not in world.objects and {id(o) for o in world.objects} == {id(beside), id(canopy), id(walker)}


def test_the_canal_recordings_ego_no_longer_drives_through_its_bollard():
    """Seed 3's canal (the labeller's check): a bollard on the ego's path; the truth reads 0 m in
    nearly every direction at one frame, and nowhere with objects off the path."""
    config = SequenceConfig(scenario="canal", seed=3, frames=40, sensor="vlp16", sequence="s")
    blocked = {}
    for fixed in (False, True):
        effects = SensorEffects(objects_off_the_path=fixed)
        frames = frame_stream(config.model_copy(update={"effects": effects}))
        blocked[fixed] = max(float(np.mean(depths < 0.5)) for *_, depths, _ in frames)
    assert blocked[False] > 0.9 and blocked[True] == 0.0


def test_the_stream_drops_them_only_in_picked_robot_worlds():
    spec = StreamSpec(run_seed=0, grid=GRID, num_history=1, frames=(6, 6), path_objects=1.0)
    drawn = [drawn_world(0, i, (6, 6)) for i in range(40)]
    for i, config in enumerate(drawn):
        if config.vehicle != "ugv":
            assert spec._path_objects(config, i, None) is None  # cars keep their worlds
    none = StreamSpec(run_seed=0, grid=GRID, num_history=1, frames=(6, 6))
    robot = next(i for i, c in enumerate(drawn) if c.vehicle == "ugv")
    assert none._path_objects(drawn[robot], robot, None) is None
    world = spec._path_objects(drawn[robot], robot, None)
    assert world is not None
