"""The navigation benchmark's parts against answers worked out by hand: the robot's motion, the
footprint's contacts, the static-geometry raster, the two costmap layers, the voxel layer and the
planner on a known costmap."""

import math

import numpy as np
import pytest

from cad_train.common.profiles import UGV
from cad_train.nav.contact import NEGATIVE, OTHER, boxes_overlap, circles_overlap, wheel_contact
from cad_train.nav.costmap import OdomRaster, cad_grid, obstacle_layer
from cad_train.nav.motion import MotionTracker
from cad_train.nav.planner import PlannerParams, RouteFollower, _inside
from cad_train.nav.robot import Odometry, RobotSpec, RobotState, step
from cad_train.nav.scenarios import PASSAGE
from cad_train.nav.terrain import OBJECT, STEP, VOID, Terrain
from cad_train.nav.voxels import VoxelLayer, VoxelParams
from cad_train.nav.world_sim import Walkers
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


def _hall(gap: bool, width: float = 2.0) -> World:
    """A 20 m hall split by a wall across x = 0, with or without a gap of `width` m around y = 0."""
    world = World("hall", Ground.flat(-10, -10, 10, 10, material="floor"), Path(np.array([[-5, 0], [5, 0]]), 1.0))
    rng = np.random.default_rng(0)
    if gap:
        length = 5.75 - width / 2
        for side in (-1, 1):
            world.add(ob.wall_box(0.1, length, 2.0), rng, 0.0, side * (width / 2 + length))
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
    # a 1.0 m gap fits the 0.7 m footprint, not the planner's circles, margin and a cell (1.06 m)
    narrow = Terrain.of(_hall(gap=True, width=1.0), UGV, around=route)
    assert narrow.reachable(route[0], route[1])
    assert not narrow.reachable(route[0], route[1], passage=PASSAGE)
    assert Terrain.of(_hall(gap=True, width=1.3), UGV, around=route).reachable(route[0], route[1], passage=PASSAGE)
    # the stricter room is not asked for within `ends` of the start: a run may start in a tight spot
    assert narrow.reachable(np.array([-0.5, 0.0]), route[1], passage=PASSAGE, ends=1.0)
    assert not narrow.reachable(np.array([-1.5, 0.0]), route[1], passage=PASSAGE, ends=1.0)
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
        plan = follower.plan(state, lambda p: p, raster, 0.1 * k)
        state = step(state, SPEC, plan.v, plan.w, 0.1)
        centres, radius = SPEC.circles()
        for off in centres:
            x, y = state.x + off * math.cos(state.yaw), state.y + off * math.sin(state.yaw)
            assert np.min(np.hypot(cells[wall][:, 0] - x, cells[wall][:, 1] - y)) > radius - 0.05
        if math.hypot(state.x - 5.0, state.y) < 0.5:
            break
    assert math.hypot(state.x - 5.0, state.y) < 0.5, (state.x, state.y)


def _raster_with(discs: list[tuple[float, float, float]], wall_y: float | None = None) -> OdomRaster:
    """A raster over -8..8 m with lethal discs (x, y, radius) and, optionally, a dotted wall along
    y = wall_y (every third cell marked, as an ObstacleLayer marks a wall seen at a glancing angle)."""
    raster = OdomRaster.around(np.array([[-8.0, -8.0], [8.0, 8.0]]), 0.0)
    cells = raster.centres(slice(0, raster.lethal.shape[0]), slice(0, raster.lethal.shape[1]))
    for x, y, r in discs:
        raster.lethal |= np.hypot(cells[..., 0] - x, cells[..., 1] - y) <= r
    if wall_y is not None:
        row = int((wall_y - raster.y0) / raster.resolution)
        raster.lethal[row, ::3] = True
    return raster


def test_the_motion_tracker_measures_a_walker_and_leaves_poles_and_dotted_walls_static():
    tracker = MotionTracker()
    velocity = np.array([1.0, -0.5])
    rows, cols = slice(0, 160), slice(0, 160)
    for k in range(8):
        t = 0.1 * k
        walker = np.array([-3.0, 2.0]) + velocity * t
        raster = _raster_with([(*walker, 0.2), (2.0, -2.0, 0.1)], wall_y=4.0)
        centres = raster.centres(rows, cols)
        tracker.update(raster, rows, cols, centres, t)
        tracker.update(raster, rows, cols, centres, t + 0.05)  # the same costmap again: no new measurement
    moving = tracker.moving()
    assert len(moving.radii) == 1
    assert np.allclose(moving.velocities[0], velocity, atol=0.1)
    assert np.allclose(moving.at(np.array([1.0]))[0, 0], walker + velocity, atol=0.15)


def _crossing_run(track_motion: bool) -> tuple[float, float]:
    """The robot drives along y = 0 at full speed to x = 7 while a walker crosses its way at x = 3.2 from
    y = -2.5 at 1 m/s, timed to meet it; the walker does not yield (a test of the planner alone).
    Returns the least distance between footprint and walker's disc and where the robot ended."""
    params = PlannerParams(track_motion=track_motion)
    follower = RouteFollower(np.array([[0.0, 0.0], [7.0, 0.0]]), SPEC, params)
    state = RobotState(0.0, 0.0, 0.0, SPEC.max_speed)
    closest = math.inf
    for k in range(200):
        t = 0.1 * k
        walker = np.array([3.2, -2.5 + 1.0 * t])
        raster = _raster_with([(*walker, 0.25)])
        plan = follower.plan(state, lambda p: p, raster, t)
        for _ in range(2):
            state = step(state, SPEC, plan.v, plan.w, 0.05)
        corners = SPEC.footprint(state.x, state.y, state.yaw)
        inside = _inside(walker[None, None], SPEC, state)[0, 0]
        edges = min(_point_segment(walker, corners[i], corners[(i + 1) % 4]) for i in range(4))
        closest = min(closest, 0.0 if inside else edges - 0.25)
    return closest, state.x


def _point_segment(p, a, b) -> float:
    u = np.clip((p - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
    return float(np.hypot(*(p - a - u * (b - a))))


def test_the_planner_lets_a_crossing_walker_pass_where_the_walkers_present_cells_alone_would_not():
    blind, _ = _crossing_run(track_motion=False)
    assert blind <= 0.0  # planning on where the walker is, the robot meets it
    clear, end = _crossing_run(track_motion=True)
    assert clear > 0.1 and end > 6.5  # it keeps clear of the walker, then drives on to the goal


def test_a_walker_kept_waiting_by_a_standing_robot_steps_aside_and_walks_on():
    def walk(patience: float) -> tuple[float, float]:
        world = World("hall", Ground.flat(-10, -10, 10, 10, material="floor"), Path(np.array([[-5, 0], [5, 0]]), 1.0))
        towards = Path(np.array([[6.0, 0.0], [-6.0, 0.0]]), 1.0)
        world.add(ob.pedestrian, np.random.default_rng(0), 0.0, 0.0, 0.0, towards)
        walkers, robot, closest = Walkers(world, patience=patience), np.zeros(2), math.inf
        for k in range(300):
            walkers.step(robot, 0.05 * k, 0.05)
            closest = min(closest, float(np.hypot(*walkers.positions(0.05 * (k + 1))[0])))
        return float(walkers.positions(15.0)[0, 0]), closest

    x, closest = walk(patience=2.0)
    assert x < -1.0 and closest >= 1.0  # past the robot, having kept its distance
    x, _ = walk(patience=math.inf)
    assert x == pytest.approx(1.6, abs=0.1)  # without patience: waiting at reach, for ever
