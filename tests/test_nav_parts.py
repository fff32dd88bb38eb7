"""The navigation benchmark's parts against answers worked out by hand: the robot's motion, the
footprint's contacts, the static-geometry raster, the two costmap layers, the voxel layer and the
planner on a known costmap."""

import math

import numpy as np
import pytest

from cad_layer.profiles import UGV
from cad_train.nav.contact import NEGATIVE, OTHER, boxes_overlap, circles_overlap, wheel_contact
from cad_train.nav.costmap import OdomRaster, cad_grid, obstacle_layer
from cad_train.nav.planner import RouteFollower
from cad_train.nav.robot import Odometry, RobotSpec, RobotState, step
from cad_train.nav.terrain import OBJECT, STEP, VOID, Terrain
from cad_train.nav.voxels import VoxelLayer, VoxelParams
from cad_train.sim import objects as ob
from cad_train.sim.ground import Ground
from cad_train.sim.objects import Path
from cad_train.sim.world import World

SPEC = RobotSpec()


def test_the_robot_reaches_commands_at_its_acceleration_limits():
    state = RobotState(0.0, 0.0, 0.0)
    for k in range(5):
        state = step(state, SPEC, 5.0, 0.0, 0.1)
        assert state.v == pytest.approx(min(SPEC.max_accel * 0.1 * (k + 1), SPEC.max_speed))
    for _ in range(20):
        state = step(state, SPEC, 5.0, 9.0, 0.1)
    assert state.v == pytest.approx(SPEC.max_speed) and state.w == pytest.approx(SPEC.max_turn_rate)
    # Driving a full circle at constant (v, w) comes back to the start (exact arc integration).
    state = RobotState(0.0, 0.0, 0.0, 1.0, 1.0)
    for _ in range(int(round(2 * math.pi / 0.01))):
        state = step(state, SPEC, 1.0, 1.0, 0.01)
    assert math.hypot(state.x, state.y) < 0.02


def test_odometry_without_errors_follows_the_robot_and_with_errors_drifts_within_its_bounds():
    rng = np.random.default_rng(0)
    exact = Odometry(
        SPEC.model_copy(update={"odom_scale_error": 0.0, "odom_yaw_drift": 0.0}), RobotState(1, 2, 0.3), rng
    )
    drifting = Odometry(SPEC, RobotState(1, 2, 0.3), rng)
    state = RobotState(1, 2, 0.3)
    for _ in range(300):
        state = step(state, SPEC, 1.0, 0.2, 0.1)
        exact.update(state, 0.1)
        drifting.update(state, 0.1)
    assert exact.pose() == pytest.approx((state.x, state.y, state.yaw), abs=1e-9)
    travelled = 30.0
    assert math.hypot(drifting.x - state.x, drifting.y - state.y) < 0.2 * travelled
    assert abs(drifting.yaw - state.yaw) <= SPEC.odom_yaw_drift * 30.0 + 1e-9


def test_the_footprint_circles_cover_the_footprint():
    centres, radius = SPEC.circles()
    xs, ys = np.meshgrid(
        np.linspace(-SPEC.length / 2, SPEC.length / 2, 41), np.linspace(-SPEC.width / 2, SPEC.width / 2, 31)
    )
    distance = np.min(np.hypot(xs[..., None] - centres, ys[..., None]), axis=-1)
    assert distance.max() <= radius + 1e-9
    assert radius < math.hypot(SPEC.length, SPEC.width) / 2  # tighter than one circumscribed circle


def test_boxes_and_circles_overlap_the_footprint_as_drawn():
    foot = SPEC.footprint(0.0, 0.0, 0.0)  # 0.9 x 0.7 around the origin
    boxes = np.array(
        [
            [0.6, 0.0, 0.0, 0.2, 0.2, 0, 1, 1],  # reaches x 0.4 < 0.45: overlap
            [0.7, 0.0, 0.0, 0.2, 0.2, 0, 1, 2],  # starts at x 0.5: apart
            [0.75, 0.6, math.pi / 4, 0.2, 0.2, 0, 1, 3],  # diagonal, corner at 0.47, 0.32... apart by the box's axes
            [0.0, 0.0, 0.3, 5.0, 0.01, 0, 1, 4],  # a thin bar across: overlap
        ]
    )
    assert boxes_overlap(foot, boxes).tolist() == [True, False, False, True]
    circles = np.array([[0.55, 0.0, 0.11, 0, 1, 1], [0.55, 0.0, 0.09, 0, 1, 2], [0.5, 0.4, 0.08, 0, 1, 3]])
    # The corner (0.45, 0.35) is 0.0707 from (0.5, 0.4).
    assert circles_overlap(foot, circles).tolist() == [True, False, True]
    turned = SPEC.footprint(0.0, 0.0, math.pi / 2)  # now 0.7 along x and 0.9 along y
    assert circles_overlap(turned, circles[:2]).tolist() == [False, False]
    assert circles_overlap(turned, circles[:2][:, [1, 0, 2, 3, 4, 5]]).tolist() == [True, False]


def _stepped_ground(drop: float) -> Ground:
    g = Ground.flat(-5, -5, 5, 5, material="floor")
    g.fill(1.0, -5, 5, 5, -drop)
    return g


def test_wheels_over_a_drop_or_up_a_step_collide_and_a_ramp_does_not():
    before = SPEC.wheels(0.5, 0.0, 0.0)
    after = SPEC.wheels(0.8, 0.0, 0.0)  # the front wheels cross x = 1.0
    assert wheel_contact(_stepped_ground(0.15), before, after, UGV).kind == NEGATIVE
    assert wheel_contact(_stepped_ground(-0.15), before, after, UGV).kind == OTHER
    assert wheel_contact(_stepped_ground(0.05), before, after, UGV) is None  # below the step height
    ramp = Ground.flat(-5, -5, 5, 5, material="floor")
    ramp.ramp(0.5, -5, 3.0, 5, 0.0, -0.3, axis="x")
    assert wheel_contact(ramp, before, after, UGV) is None
    void = Ground.flat(-5, -5, 5, 5, material="floor")
    void.void(1.0, -5, 5, 5)
    assert wheel_contact(void, before, after, UGV).kind == NEGATIVE


def _hall(gap: bool) -> World:
    """A 20 m hall split by a wall across x = 0, with or without a 2 m gap at y = -1..1."""
    world = World("hall", Ground.flat(-10, -10, 10, 10, material="floor"), Path(np.array([[-5, 0], [5, 0]]), 1.0))
    rng = np.random.default_rng(0)
    if gap:
        for y in (-5.75, 5.75):
            world.add(ob.wall_box(0.1, 4.75, 2.0), rng, 0.0, y)
    else:
        world.add(ob.wall_box(0.1, 10.5, 2.0), rng, 0.0, 0.0)
    return world


def test_the_terrain_raster_knows_walls_steps_and_voids_and_what_is_reachable():
    closed, opened = _hall(gap=False), _hall(gap=True)
    route = np.array([[-5.0, 0.0], [5.0, 0.0]])
    t_closed = Terrain.of(closed, UGV, around=route)
    assert t_closed.kind[t_closed.cell(np.array([0.0, 0.0]))] == OBJECT
    assert not t_closed.reachable(route[0], route[1])
    assert Terrain.of(opened, UGV, around=route).reachable(route[0], route[1])
    world = World("pit", _stepped_ground(0.3), Path(route, 1.0))
    world.ground.void(3.0, -5, 5, 5)
    terrain = Terrain.of(world, UGV, around=route)
    assert terrain.kind[terrain.cell(np.array([1.0, 0.0]))] == STEP
    assert terrain.kind[terrain.cell(np.array([4.0, 0.0]))] == VOID
    assert not terrain.reachable(np.array([-3.0, 0.0]), np.array([2.0, 0.0]))


def test_an_obstacle_layer_clears_up_to_the_border_marks_it_and_keeps_marks_elsewhere():
    raster = OdomRaster.around(np.array([[-10.0, -10.0], [10.0, 10.0]]), 0.0)
    r, c, _ = raster.index(np.array([[2.05, 0.05], [-3.05, 2.05]]))
    raster.lethal[r, c] = True  # a stale mark on the ray ahead, one between two rays
    depths = np.full(8, 15.0)
    depths[4] = 5.0  # ray 4 points along +x (phi = -pi + 4.5 * pi/4 = pi/8): see outputs.ray_angles
    out = obstacle_layer(raster, depths, (0.0, 0.0, -math.pi / 8), 15.0)
    assert not out.lethal[r[0], c[0]]  # cleared: the ray passes over it
    end = out.index(np.array([[5.0, 0.0]]))
    assert out.lethal[end[0][0], end[1][0]]
    assert raster.lethal[r[0], c[0]]  # the input raster is not changed
    assert out.lethal.sum() == 2  # the new border and the mark that no ray crossed


def test_the_cad_grid_layer_is_the_nodes_occupancy():
    raster = OdomRaster.around(np.array([[-20.0, -20.0], [20.0, 20.0]]), 0.0)
    raster.lethal[:] = True  # replaced, not merged
    depths = np.full(384, 15.0)
    depths[:] = 4.0
    out = cad_grid(raster, depths, (1.0, 2.0, 0.3), 15.0)
    rows, cols, _ = out.index(np.array([[1.0 + 3.0, 2.0], [1.0 + 6.0, 2.0], [1.0 + 16.0, 2.0]]))
    assert out.lethal[rows, cols].tolist() == [False, True, False]  # free, from the border to R, beyond R


def test_the_voxel_layer_marks_in_its_band_clears_its_frustum_and_decays():
    layer = VoxelLayer(VoxelParams(decay=5.0))
    sensor = np.array([0.0, 0.0, 0.8])
    layer.update(np.array([[3.0, 0.0, 0.5], [3.0, 0.0, 0.1], [1.0, 0.0, 0.4]]), sensor, 0.0)
    assert len(layer.keys) == 2  # 0.1 m is below the band
    layer.update(np.zeros((0, 3)), sensor, 1.0)  # nothing seen: the frustum clears (3, 0, 0.5)...
    assert len(layer.keys) == 1  # ...but (1, 0, 0.4) lies below the lowest beam (-18 deg < -15): kept
    layer.update(np.zeros((0, 3)), sensor, 6.0)
    assert len(layer.keys) == 0  # decayed
    raster = OdomRaster.around(np.array([[-5.0, -5.0], [5.0, 5.0]]), 0.0)
    layer.update(np.array([[2.0, 1.0, 0.6]]), sensor, 7.0)
    out = layer.raster(raster)
    assert out.lethal.sum() == 1 and out.lethal[out.index(np.array([[2.05, 1.05]]))[:2]][0]


def test_the_planner_finds_the_gap_in_a_wall_across_its_route():
    raster = OdomRaster.around(np.array([[-8.0, -8.0], [8.0, 8.0]]), 0.0)
    cells = raster.centres(slice(0, raster.lethal.shape[0]), slice(0, raster.lethal.shape[1]))
    wall = (np.abs(cells[..., 0]) < 0.1) & ~((cells[..., 1] > 1.5) & (cells[..., 1] < 3.0))
    raster.lethal[:] = wall
    route = np.array([[-5.0, 0.0], [5.0, 0.0]])
    follower = RouteFollower(route, SPEC)
    state = RobotState(-5.0, 0.0, 0.0)
    for k in range(400):
        plan = follower.plan(state, lambda p: p, raster, 0.1 * k, 0.1)
        state = step(state, SPEC, plan.v, plan.w, 0.1)
        centres, radius = SPEC.circles()
        for off in centres:
            x, y = state.x + off * math.cos(state.yaw), state.y + off * math.sin(state.yaw)
            assert np.min(np.hypot(cells[wall][:, 0] - x, cells[wall][:, 1] - y)) > radius - 0.05
        if math.hypot(state.x - 5.0, state.y) < 0.5:
            break
    assert math.hypot(state.x - 5.0, state.y) < 0.5, (state.x, state.y)
