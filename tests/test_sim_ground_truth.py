"""CAD ground truth on analytic scenes: walls, poles, drops, canopies, curbs, ramps, stairs."""

import math

import numpy as np
import pytest

from cad_train.common.profiles import UGV
from cad_train.data.labels import FREE, NEGATIVE, OTHER, THIN
from cad_train.sim.ground import Ground
from cad_train.sim.ground_truth import accessible_depth
from tests.sim_scenes import ANGLES, GRID, box, cylinder, empty_world, pose_of, shape

RNG = np.random.default_rng(0)


def truth(world, angles=ANGLES, vehicle=UGV):
    return accessible_depth(
        world.ground, world.primitives_at(0.0), pose_of(world, vehicle), angles, vehicle, GRID.radius
    )


def test_empty_world_is_free_to_R():
    depth, category = truth(empty_world())
    np.testing.assert_array_equal(depth, GRID.radius)
    np.testing.assert_array_equal(category, FREE)


def test_wall_at_7_m_gives_7_m_over_the_directions_it_spans():
    world = empty_world()
    world.add(shape(box(0.1, 3.0, 0.0, 2.5)), RNG, 7.1, 0.0)  # near face on x = 7, y in [-3, 3]
    depth, category = truth(world)
    spans = np.abs(7.0 * np.tan(ANGLES)) < 3.0
    spans &= np.cos(ANGLES) > 0
    np.testing.assert_allclose(depth[spans], 7.0 / np.cos(ANGLES[spans]), atol=1e-9)
    assert (category[spans] == OTHER).all() and (depth[~spans] == GRID.radius).all()
    assert depth[spans].min() == pytest.approx(7.0, abs=0.01)


@pytest.mark.parametrize(("radius", "distance"), [(0.05, 4.0), (0.1, 10.0), (0.3, 6.0)])
def test_pole_spans_its_angular_width(radius, distance):
    world = empty_world()
    world.add(shape(cylinder(radius, 0.0, 3.0), thin=True), RNG, distance, 0.0)
    depth, category = truth(world)
    half_width = math.asin(radius / distance)
    inside = np.abs(ANGLES) < half_width
    np.testing.assert_array_equal(category[inside], THIN)
    assert (depth[~inside] == GRID.radius).all()
    expected = distance * np.cos(ANGLES[inside]) - np.sqrt(radius**2 - (distance * np.sin(ANGLES[inside])) ** 2)
    np.testing.assert_allclose(depth[inside], expected, atol=1e-9)
    # The number of rays it blocks is its angular width over the ray spacing (rays at bin centres).
    assert abs(inside.sum() - 2 * half_width / GRID.direction_step) <= 1.0


def test_drop_edge_at_5_m_is_negative():
    ground = Ground.flat(-40, -40, 40, 40)
    ground.void(5.0, -40, 40, 40)  # a cliff with no bottom in reach
    depth, category = truth(empty_world(ground))
    ahead = np.abs(5.0 * np.tan(ANGLES)) < 40 - 1e-6
    ahead &= (np.cos(ANGLES) > 0) & (5.0 / np.cos(ANGLES) < GRID.radius)
    np.testing.assert_allclose(depth[ahead], 5.0 / np.cos(ANGLES[ahead]), atol=0.01)
    assert (category[ahead] == NEGATIVE).all()


def test_canopy_above_the_vehicle_does_not_block_but_its_trunk_does():
    world = empty_world()
    world.add(shape(cylinder(2.0, UGV.vehicle_height + 0.5, 5.0)), RNG, 6.0, 0.0)
    depth, _ = truth(world)
    np.testing.assert_array_equal(depth, GRID.radius)
    world.add(shape(cylinder(0.2, 0.0, UGV.vehicle_height + 1.0), thin=True), RNG, 6.0, 0.0)
    depth, category = truth(world)
    assert depth[np.argmin(np.abs(ANGLES))] == pytest.approx(5.8, abs=0.01) and THIN in category


def test_objects_lower_than_the_step_height_do_not_block():
    world = empty_world()
    world.add(shape(box(0.3, 2.0, 0.0, UGV.step_height * 0.8)), RNG, 4.0, 0.0)  # a cable cover
    np.testing.assert_array_equal(truth(world)[0], GRID.radius)


@pytest.mark.parametrize(("step", "blocks"), [(0.12, True), (-0.12, True), (0.05, False), (-0.05, False)])
def test_curbs_up_and_down_block_only_above_the_step_height(step, blocks):
    ground = Ground.flat(-40, -40, 40, 40)
    ground.fill(6.0, -40, 40, 40, step)
    depth, category = truth(empty_world(ground))
    forward = np.argmin(np.abs(ANGLES))
    if blocks:
        assert depth[forward] == pytest.approx(6.0 / math.cos(ANGLES[forward]), abs=0.01)
        assert category[forward] == (NEGATIVE if step < 0 else OTHER)
    else:
        assert depth[forward] == GRID.radius


def test_a_drivable_ramp_is_free_and_downward_stairs_stop_at_the_first_edge():
    ground = Ground.flat(-40, -40, 40, 40)
    ground.ramp(3.0, -5, 13.0, 5, 0.0, 1.0, axis="x")  # 10% slope
    ground.fill(13.0, -5, 40, 5, 1.0)
    depth, _ = truth(empty_world(ground))
    assert depth[np.argmin(np.abs(ANGLES))] == GRID.radius
    ground = Ground.flat(-40, -40, 40, 40)
    ground.stairs(4.0, -5, 8.0, 5, 0.0, -0.17, 0.3, axis="x")
    depth, category = truth(empty_world(ground))
    forward = np.argmin(np.abs(ANGLES))
    assert depth[forward] == pytest.approx(4.0 / math.cos(ANGLES[forward]), abs=0.01)
    assert category[forward] == NEGATIVE


def test_step_height_is_measured_from_the_local_ground():
    # A 0.5 m box on a raised platform 0.12 m high still blocks; the platform edge blocks first.
    ground = Ground.flat(-40, -40, 40, 40)
    ground.fill(3.0, -40, 40, 40, 0.6)
    world = empty_world(ground)
    world.add(shape(box(0.2, 1.0, 0.0, 0.5)), RNG, 8.0, 0.0)
    depth, category = truth(world)
    forward = np.argmin(np.abs(ANGLES))
    assert depth[forward] == pytest.approx(3.0 / math.cos(ANGLES[forward]), abs=0.01) and category[forward] == OTHER


def test_a_street_sidewalk_rises_by_its_cross_slope_and_its_curb_cuts_meet_it():
    from cad_train.sim.scenarios import build_world

    params = {"road_half_width": 3.5, "sidewalk_width": 4.0, "curb_height": (0.06, 0.06)}
    flat = build_world("street", 3, **params).ground
    sloped = build_world("street", 3, **params, sidewalk_cross_slope=0.04).ground
    xs = np.linspace(-20, 20, 400)
    for sign in (1, -1):
        for y, expected in ((3.6, 0.06 + 0.004), (5.5, 0.06 + 0.08), (7.4, 0.06 + 0.156), (9.0, 0.06 + 0.16)):
            heights = sloped.height_at(xs, np.full_like(xs, sign * y))
            # every x but the curb cuts' (two per side, 2 m wide), within the pavement's 1 cm roughness
            assert np.mean(np.abs(heights - expected) < 0.011) > 0.85, (sign, y)
        np.testing.assert_allclose(flat.height_at(xs, np.full_like(xs, sign * 5.5)), 0.06, atol=0.011)
    # across the sloped sidewalk and its curb cuts, nothing steps up or down more than the roughness
    ys = np.arange(3.6, 7.4, 0.05)
    for x in xs[::20]:
        profile = sloped.height_at(np.full_like(ys, x), ys)
        assert np.abs(np.diff(profile)).max() < 0.03


def test_a_hedge_bare_at_its_foot_blocks_at_its_face_and_shows_the_ground_under_it():
    from cad_train.sim import objects as ob
    from cad_train.sim.lidar import simulate_scan
    from cad_train.sim.sensors import SENSORS

    world = empty_world()
    world.add(ob.hedge(8.0, 1.0, 0.3, 1.2), np.random.default_rng(1), 0.0, 5.5)  # along x, its face near y = 5
    hedge = world.objects[-1]
    assert {p.semantic for p in hedge.primitives} == {ob.VEGETATION} and len(hedge.primitives) >= 5
    face = min(5.5 + p.y - p.hy for p in hedge.primitives)
    assert 4.9 <= face <= 5.2 and all(p.z0 == 0.3 and p.z1 >= 0.6 for p in hedge.primitives)
    depth, category = truth(world)
    left = np.argmin(np.abs(ANGLES - math.pi / 2))
    assert 4.9 <= depth[left] <= 5.2 and category[left] == OTHER  # 0.3 m of bare stems: no robot passes under
    pose = pose_of(world)
    scan = simulate_scan(world, world.primitives_at(0.0), world.ground.native(), SENSORS["os1-64"], pose,
                         np.random.default_rng(0))  # fmt: skip
    xyz = scan.world_xyz
    under = (np.abs(xyz[:, 0]) < 3.5) & (xyz[:, 1] > 5.3) & (xyz[:, 1] < 5.7)
    assert (xyz[under, 2] < 0.05).any()  # a beam below the leaves reaches the ground beneath the hedge


def test_hedges_line_a_streets_sidewalks_and_leave_every_other_draw_as_it_was():
    from cad_train.sim.scenarios import build_world

    params = {"road_half_width": 3.5, "sidewalk_width": 4.0}
    plain, hedged = build_world("street", 3, **params), build_world("street", 3, **params, hedges=0.8)
    same = [(o.name, o.x, o.y, o.primitives) for o in plain.objects]
    assert [(o.name, o.x, o.y, o.primitives) for o in hedged.objects[: len(same)]] == same
    hedges = hedged.objects[len(same) :]
    assert hedges and {o.name for o in hedges} == {"hedge"}
    assert all(7.5 + 0.35 <= abs(o.y) <= 7.5 + 0.9 for o in hedges)  # on the terrain behind the 7.5 m edge
    for sign in (1, -1):  # about 0.8 of each edge within the street's 90 m
        xs = np.linspace(-45, 45, 901)
        covered = np.zeros_like(xs, bool)
        for o in (o for o in hedges if np.sign(o.y) == sign):
            covered |= np.abs(xs - o.x) <= sum(2 * p.hx for p in o.primitives) / 2
        assert 0.55 <= covered.mean() <= 0.98, (sign, covered.mean())


def test_a_loading_docks_edge_is_a_drop_its_racks_let_a_low_robot_pass_and_its_pallets_and_forks_block():
    """The loading dock (an unseen family for the auto-label study): from the robot's lane, 2-4 m
    from the edge, the direction to the edge ends there as a drop, with or without a trailer backed
    up past it; the racks' lowest beams hang 1.5-1.8 m up, over a 1 m robot, so a ray between
    their uprights runs on to the back wall; an empty pallet's 0.15 m deck and a forklift's forks,
    5-12 cm above the floor 1.1 m ahead of its mast, block."""
    from cad_train.sim import objects as ob
    from cad_train.sim.scenarios import build_world

    left, right = (int(np.argmin(np.abs(ANGLES - a))) for a in (math.pi / 2, -math.pi / 2))
    for trucks in (0.0, 1.0):
        world = build_world("loading_dock", 4, truck_share=trucks, pallets=0, forklifts=0, pedestrians=0)
        world.ego_path.phase = 1.35  # half way between two of the racks' uprights (2.7 m apart)
        x0, y0, _ = world.ego_path.pose_at(0.0)
        lane = -y0
        depth, category = truth(world)
        assert 2.0 <= lane <= 4.0 and depth[left] == pytest.approx(lane, abs=0.06) and category[left] == NEGATIVE
        racks = [o for o in world.objects if o.name == "rack"]
        posts = np.array([p.x for p in racks[0].primitives if p.hx < 0.1])
        assert len(racks) >= 2 and np.min(np.abs(posts - x0)) > 1.0
        assert depth[right] == pytest.approx(min(14.0 - lane, GRID.radius), abs=0.06)  # the back wall
    rng = np.random.default_rng(0)
    for factory, name in ((ob.pallet, "pallet"), (ob.forklift, "forklift")):
        world = empty_world()
        while True:  # an empty pallet: its deck alone
            obj = world.add(factory, rng, 5.0, 0.0, math.pi)  # a forklift facing the robot, forks first
            if name != "pallet" or len(obj.primitives) == 1:
                break
            world.objects.pop()
        depth, _ = truth(world)
        reach = 5.0 - 0.6 if name == "pallet" else 5.0 - 2.25  # the deck's face; the forks' tips
        assert depth[np.abs(ANGLES) < 0.15].min() == pytest.approx(reach, abs=0.06)
