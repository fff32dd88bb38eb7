"""Simulated LiDAR returns: on the world's surfaces, never inside the accessible region."""

import numpy as np
import pytest

from cad_train.common.profiles import UGV
from cad_train.sim.ground import Ground
from cad_train.sim.ground_truth import accessible_depth
from cad_train.sim.lidar import SensorEffects, simulate_scan
from cad_train.sim.objects import VEGETATION, Primitive
from cad_train.sim.scenarios import build_world
from cad_train.sim.sensors import SENSORS
from tests.sim_scenes import GRID, box, cylinder, empty_world, shape

EXACT_VLP16 = SENSORS["vlp16"].model_copy(update={"range_noise": 0.0, "dropout": 0.0, "far_dropout": 0.0})


def scan_of(world, sensor=EXACT_VLP16, t=0.0, seed=0):
    pose = world.ego_pose(t, UGV.sensor_height)
    primitives = world.primitives_at(t)
    return (
        simulate_scan(world, primitives, world.ground.native(), sensor, pose, np.random.default_rng(seed)),
        primitives,
        pose,
    )


def distance_to_surface(p, primitives):
    """Distance from world points (N, 3) to the nearest primitive surface."""
    best = np.full(len(p), np.inf)
    for b in primitives.boxes:
        c, s = np.cos(b[2]), np.sin(b[2])
        lx = c * (p[:, 0] - b[0]) + s * (p[:, 1] - b[1])
        ly = -s * (p[:, 0] - b[0]) + c * (p[:, 1] - b[1])
        zc, hz = (b[5] + b[6]) / 2, (b[6] - b[5]) / 2
        q = np.abs(np.column_stack([lx, ly, p[:, 2] - zc])) - [b[3], b[4], hz]
        outside = np.linalg.norm(np.maximum(q, 0), axis=1)
        best = np.minimum(best, np.abs(outside + np.minimum(q.max(axis=1), 0)))
    for cyl in primitives.cylinders:
        rho = np.hypot(p[:, 0] - cyl[0], p[:, 1] - cyl[1]) - cyl[2]
        zc, hz = (cyl[3] + cyl[4]) / 2, (cyl[4] - cyl[3]) / 2
        q = np.column_stack([rho, np.abs(p[:, 2] - zc) - hz])
        best = np.minimum(best, np.abs(np.linalg.norm(np.maximum(q, 0), axis=1) + np.minimum(q.max(axis=1), 0)))
    return best


def test_every_return_lies_on_a_surface_of_the_world():
    world = build_world("street", seed=4)
    scan, primitives, _ = scan_of(world, t=3.0)
    on_object = scan.object_id > 0
    assert on_object.sum() > 500 and (~on_object).sum() > 5000
    assert distance_to_surface(scan.world_xyz[on_object], primitives).max() < 1e-6
    # Ground returns: on the top of their cell, or on the vertical side of a step between cells
    # (curbs, and the centimetre roughness of the pavement that grazing rays catch).
    g, p = world.ground, scan.world_xyz[~on_object]
    top = np.abs(p[:, 2] - g.height_at(p[:, 0], p[:, 1])) < 1e-6
    u = (p[:, :2] - [g.x0, g.y0]) / g.resolution
    on_cell_side = (np.abs(u - np.round(u)) < 1e-6).any(axis=1)
    assert (top | on_cell_side).all() and top.mean() > 0.3


def test_sensor_frame_points_match_the_world_hits():
    world = build_world("canal", seed=2)
    scan, _, pose = scan_of(world, t=1.0)
    np.testing.assert_allclose(scan.points[:, :3] @ pose[:3, :3].T + pose[:3, 3], scan.world_xyz, atol=1e-4)
    assert ((scan.points[:, 3] >= 0) & (scan.points[:, 3] <= 1)).all()


@pytest.mark.parametrize("scenario", ["street", "stair_hall", "park"])
def test_no_obstacle_point_lies_inside_the_accessible_region(scenario):
    world = build_world(scenario, seed=1)
    scan, primitives, pose = scan_of(world, t=2.0)
    offset = scan.world_xyz[:, :2] - pose[:2, 3]  # float64, noise-free
    r = np.hypot(offset[:, 0], offset[:, 1])
    ground_below = world.ground.height_at(scan.world_xyz[:, 0], scan.world_xyz[:, 1])
    height = scan.world_xyz[:, 2] - ground_below
    blocking = (scan.object_id > 0) & (height > UGV.step_height + 0.01) & (height < UGV.vehicle_height - 0.01)
    blocking &= r < GRID.radius
    assert blocking.sum() > 20
    yaw = np.arctan2(pose[1, 0], pose[0, 0])
    angles = np.arctan2(offset[blocking, 1], offset[blocking, 0]) - yaw  # each point's own direction
    depth, _ = accessible_depth(world.ground, primitives, pose, angles, UGV, GRID.radius)
    assert (r[blocking] >= depth - 1e-6).all()


def test_a_drop_edge_leaves_no_point_beyond_it():
    ground = Ground.flat(-40, -40, 40, 40)
    ground.void(5.0, -40, 40, 40)
    scan, _, _ = scan_of(empty_world(ground))
    assert (scan.points[:, 0] <= 5.0 + 1e-6).all()
    assert (scan.points[:, 0] > 4.0).any()  # the ground right up to the edge is seen


def test_canopy_returns_exist_above_the_vehicle_height():
    world = empty_world()
    world.add(shape(cylinder(2.0, 1.5, 5.0)), np.random.default_rng(0), 6.0, 0.0)
    world.add(shape(box(0.1, 4.0, 0.0, 3.0)), np.random.default_rng(0), -6.0, 0.0)
    scan, _, _ = scan_of(world)
    assert (scan.world_xyz[scan.object_id == 1, 2] >= 1.5 - 1e-9).all() and (scan.object_id == 1).sum() > 10


def test_noise_and_dropout_follow_the_sensor_model():
    world = empty_world()
    world.add(shape(box(0.1, 20.0, 0.0, 6.0)), np.random.default_rng(0), 8.1, 0.0)
    exact, _, _ = scan_of(world)
    noisy_model = EXACT_VLP16.model_copy(update={"range_noise": 0.05, "dropout": 0.3})
    noisy, _, _ = scan_of(world, sensor=noisy_model)
    assert 0.6 < len(noisy.points) / len(exact.points) < 0.8
    wall = noisy.object_id == 1
    x_error = noisy.points[wall, 0] - 8.0 * 1.0  # rays at small azimuths: range error ~ x error
    assert 0.03 < np.std(x_error[np.abs(noisy.points[wall, 1]) < 1.0]) < 0.07


def test_foliage_returns_reach_into_the_plant_and_only_there():
    """foliage_depth_m: a hedge's returns lie inside it, deeper than its face along their rays by an
    exponential depth of that mean (at most three times it); a wall beside it and the ground keep
    their surfaces, and the hedge's border in the ground truth stays its face."""
    world = empty_world()
    rng = np.random.default_rng(0)
    hedge = Primitive("box", 0.0, 0.0, 0.0, 1.0, VEGETATION, hx=0.5, hy=1.5)  # 1 m deep, its face at x = 4.5
    world.add(shape(hedge), rng, 5.0, 0.0)
    world.add(shape(box(0.5, 1.5, 0.0, 1.0)), rng, 0.0, 5.0)  # a building box to the left
    primitives, pose = world.primitives_at(0.0), world.ego_pose(0.0, UGV.sensor_height)

    def scan(effects):
        return simulate_scan(world, primitives, world.ground.native(), EXACT_VLP16, pose, np.random.default_rng(1),
                             effects=effects)  # fmt: skip

    solid, porous = scan(SensorEffects()), scan(SensorEffects(foliage_depth_m=0.3))
    assert len(solid.points) == len(porous.points)
    in_hedge = porous.label & 0xFFFF == VEGETATION
    assert in_hedge.sum() > 100 and (solid.label & 0xFFFF == VEGETATION).sum() == in_hedge.sum()
    extra = np.linalg.norm(porous.world_xyz - solid.world_xyz, axis=1)
    assert np.all(extra[~in_hedge] == 0)  # the wall and the ground as they were
    assert 0.2 < extra[in_hedge].mean() < 0.35 and extra[in_hedge].max() <= 0.9 + 1e-9
    assert np.all(porous.world_xyz[in_hedge, 0] > 4.5 - 1e-6)  # behind the face, never before it
    truth, _ = accessible_depth(world.ground, primitives, pose, np.array([0.0]), UGV, 15.0)
    assert abs(truth[0] - 4.5) < 0.05


def test_a_share_of_the_beams_meeting_foliage_find_a_gap_and_return_from_behind_it():
    """foliage_gaps: that share of the beams meeting a hedge 4.5-5.5 m ahead go on to the wall 3 m
    behind it or to the ground; the rest still end on the hedge, the ground truth at its face."""
    world = empty_world()
    rng = np.random.default_rng(0)
    world.add(shape(Primitive("box", 0.0, 0.0, 0.0, 1.0, VEGETATION, hx=0.5, hy=1.5)), rng, 5.0, 0.0)
    world.add(shape(box(0.2, 4.0, 0.0, 3.0)), rng, 8.7, 0.0)  # a wall, its face at x = 8.5
    primitives, pose = world.primitives_at(0.0), world.ego_pose(0.0, UGV.sensor_height)

    def scan(effects):
        return simulate_scan(world, primitives, world.ground.native(), EXACT_VLP16, pose, np.random.default_rng(1),
                             effects=effects)  # fmt: skip

    solid, gappy = scan(SensorEffects()), scan(SensorEffects(foliage_gaps=0.3))
    hedge_before = solid.label & 0xFFFF == VEGETATION
    hedge_after = gappy.label & 0xFFFF == VEGETATION
    assert hedge_before.sum() > 100
    assert 0.6 < hedge_after.sum() / hedge_before.sum() < 0.8  # about 30% went through
    assert np.all(gappy.world_xyz[hedge_after, 0] > 4.5 - 1e-6)
    behind = (gappy.world_xyz[:, 0] > 5.5) & (np.abs(gappy.world_xyz[:, 1]) < 3.0)
    on_wall = behind & (np.abs(gappy.world_xyz[:, 0] - 8.5) < 1e-6)
    on_ground = behind & (np.abs(gappy.world_xyz[:, 2]) < 1e-6)
    assert on_wall.sum() > 20 and (on_wall | on_ground).sum() == behind.sum()
    was_behind = (solid.world_xyz[:, 0] > 5.5) & (np.abs(solid.world_xyz[:, 1]) < 3.0)  # beside and over the hedge
    assert behind.sum() - was_behind.sum() > 0.2 * hedge_before.sum()
    truth, _ = accessible_depth(world.ground, primitives, pose, np.array([0.0]), UGV, 15.0)
    assert abs(truth[0] - 4.5) < 0.05


@pytest.mark.parametrize("level", [True, False])
def test_a_body_stays_level_when_its_lidar_is_pitched_on_it(level):
    """A VLP-16 pitched 15 degrees down on a robot whose body's top is 0.1 m below it. Level, the
    body's returns lie at or below that top in the vehicle's axes. Tilting with the LiDAR, as the
    benchmark sets were drawn, the box's back rises: 1.2 m behind, its top stands 0.21 m above the
    sensor, and returns there lie higher than the body's top."""
    from cad_layer.ground import Mount
    from cad_train.sim.generate import SequenceConfig, frame_stream

    body = (1.0, 1.2, 0.7, 0.7, 0.1)  # a large body: its returns lie beyond the 0.5 m minimum range
    effects = SensorEffects(ego_body=body, body_level=level)
    config = SequenceConfig(scenario="parking_lot", seed=1, frames=1, sensor="vlp16", vehicle="ugv",
                            mount_tilt_deg=(0.0, 15.0), ego_tilt_deg=0.0, effects=effects)  # fmt: skip
    _, _, _, scan, _, _ = next(iter(frame_stream(config)))
    near = scan.points[np.linalg.norm(scan.points[:, :3], axis=1) < 1.6, :3]
    vehicle_axes = near @ Mount(0.8, 0.0, 15.0).model_frame()[:3, :3].T
    assert len(near) > 50
    highest = vehicle_axes[:, 2].max()
    assert (highest <= -body[4] + 0.03) if level else highest > -body[4] + 0.05
