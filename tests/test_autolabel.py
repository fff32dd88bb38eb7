"""The offline labeller: its labels against cad-sim's exact ground truth, moving things carved out
of the static map, and the recordings it must refuse (whole output or none)."""

import json
import subprocess
import sys

import numpy as np
import pytest

from cad_layer import GridSpec
from cad_layer.ground import Mount
from cad_train.common.profiles import UGV
from cad_train.data.kitti import Sequence, sequence_vehicle
from cad_train.data.labels import read_confidence
from cad_train.label import autolabel as autolabel_module
from cad_train.label import static_map as static_map_module
from cad_train.label.autolabel import FORMAT, AutolabelSettings, autolabel, label_frame
from cad_train.label.autolabel_score import TRUSTED, real_agreement, score_against_truth
from cad_train.label.porous import PorousSettings
from cad_train.label.static_map import MapSettings, build_static_map
from cad_train.sim.generate import SequenceConfig, frame_stream, generate_sequence
from cad_train.sim.ground import Ground
from cad_train.sim.objects import OTHER_OBJECT, Path, Primitive
from cad_train.sim.world import World

CLI = [sys.executable, "-m", "cad_train"]


@pytest.fixture(scope="module")
def street(tmp_path_factory):
    root = tmp_path_factory.mktemp("autolabel")
    config = SequenceConfig(scenario="street", seed=3, frames=40, sensor="vlp16", sequence="s")
    recording = Sequence(generate_sequence(config, root / "data"))
    out = autolabel(recording, root / "auto", sequence_vehicle(recording), AutolabelSettings())
    return recording, Sequence(out)


def test_street_labels_match_the_exact_truth_where_the_labeller_is_sure(street):
    """Measured 85% within 0.5 m on observable directions, 89% where it is sure, 8% abstained,
    curbs (negative) 80% (docs/autolabel.md); the bounds leave room for noise, not for a regression."""
    scores = score_against_truth(*street)
    assert scores["trusted"] >= 0.85 and scores["observable"] >= 0.80
    assert scores["abstain"] <= 0.15
    negative, count = scores["categories"]["negative"]
    assert count > 100 and negative >= 0.70


def test_the_output_is_a_sequence_the_project_reads(street):
    recording, labelled = street
    assert len(labelled) == len(recording) and labelled.mount == recording.mount
    np.testing.assert_allclose(labelled.poses, recording.poses, atol=1e-6)
    meta = json.loads((labelled.path / "cad" / "meta.json").read_text())
    assert meta["format"] == FORMAT and meta["poses"] == "poses.txt" and meta["vehicle"]["name"] == "ugv"
    assert sequence_vehicle(labelled).name == "ugv" and 0.5 < meta["summary"]["confident_share"] <= 1.0
    confidence = read_confidence(labelled.path / "cad" / "000000.confidence", 384)
    assert ((confidence >= 0) & (confidence <= 1)).all()


def synthetic_crossing(frames: int = 10):
    """Flat ground and a wall 11 m ahead, seen from a sensor 0.8 m up driving along x, and a
    person-sized column of points crossing in front of it: a different place in every frame."""
    gx, gy = np.meshgrid(np.arange(-14.0, 11.0, 0.1), np.arange(-14.0, 14.0, 0.1))
    ground = np.stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)], 1)
    wy, wz = np.meshgrid(np.arange(-10.0, 10.0, 0.05), np.arange(0.0, 2.5, 0.05))
    wall = np.stack([np.full(wy.size, 11.0), wy.ravel(), wz.ravel()], 1)
    poses, clouds = [], []
    for k in range(frames):
        pose = np.eye(4)
        pose[:3, 3] = [0.5 * k, 0.0, 0.8]
        near = np.hypot(ground[:, 0] - pose[0, 3], ground[:, 1]) < 12.0
        zs = np.arange(0.2, 1.7, 0.05)
        person = np.stack([np.full(len(zs), 6.0), np.full(len(zs), -2.0 + 0.4 * k), zs], 1)
        poses.append(pose)
        clouds.append(np.concatenate([ground[near], wall, person]))
    return poses, clouds


def test_filled_in_ground_makes_no_step_of_its_own_and_a_drop_past_it_starts_where_the_seen_ground_ends():
    """cad-sim's ground rule along rays of a 0.2 m map sampled every 0.05 m: ground seen at 0 m,
    then cells no frame saw, filled in from their neighbours, then seen ground again."""
    r = np.arange(0.0, 15.05, 0.05)
    seen = np.ones((3, len(r)), bool)
    seen[:, (r >= 3.0) & (r < 4.0)] = False  # filled in between 3 and 4 m
    h = np.zeros((3, len(r)))
    h[0, ~seen[0]] = 0.12  # filled from a column's base: 12 cm up, a step's worth
    h[1, r >= 4.0] = -0.5  # seen again half a metre lower: a stairwell
    h[2, r >= 4.0] = 0.3  # seen again 0.3 m higher: a platform
    steps = autolabel_module._ground_steps
    depth, down = steps(h, 0.0, r, 0.08, 0.2, seen)
    assert depth[0] == np.inf  # no false step at 3 m: the filled stretch carries the seen height
    assert depth[1] == pytest.approx(3.0) and down[1]  # the drop begins where the seen ground ended
    assert depth[2] == pytest.approx(3.9) and not down[2]  # a rise is placed where it is seen
    unseen_too, _ = steps(h, 0.0, r, 0.08, 0.2)  # every cell taken as seen: the filled height blocks
    assert unseen_too[0] == pytest.approx(2.9)


def test_a_void_of_the_edge_rule_past_filled_ground_starts_where_the_seen_ground_ends_and_another_where_met():
    """Ground seen to 3 m, filled in to 3.4 m, then a void (NaN) from 3.4 m: a void of the edge rule
    (the strip of a drop's edge a far ring crossed) begins where the seen ground ended, as the step
    down it stands for would; a void past a gap between rings begins where it is met."""
    r = np.arange(0.0, 15.05, 0.05)
    seen = np.ones((2, len(r)), bool)
    seen[:, r >= 3.0] = False
    h = np.zeros((2, len(r)))
    h[:, r >= 3.4] = np.nan
    edge = np.zeros((2, len(r)), bool)
    edge[0, r >= 3.4] = True
    depth, down = autolabel_module._ground_steps(h, 0.0, r, 0.08, 0.2, seen, 0.1, edge)
    assert depth[0] == pytest.approx(3.0) and down[0]
    assert depth[1] == pytest.approx(3.4) and down[1]


def test_a_hill_seen_ring_by_ring_makes_no_step_across_its_gaps_but_a_kerb_and_a_drop_do():
    """Ground seen in 0.2 m patches 1.5 m apart (a VLP-16's far rings), filled in between: a 10%
    hillside rises 0.135 m from one patch to the next, more than the 8 cm step, though no step is
    there (MapSettings.gap_slope). A kerb across a short gap, a tall one across a long gap and a
    drop across a gap still block."""
    r = np.arange(0.0, 15.05, 0.05)
    steps = autolabel_module._ground_steps
    rings = np.zeros((1, len(r)), bool)
    rings[0, (r % 1.5) < 0.2 - 1e-9] = True
    hill = 0.1 * r[None, :]
    assert steps(hill, 0.0, r, 0.08, 0.2, rings)[0][0] == pytest.approx(1.4)  # without the slope: a step
    assert steps(hill, 0.0, r, 0.08, 0.2, rings, gap_slope=0.1)[0][0] == np.inf
    seen = np.ones((3, len(r)), bool)
    h = np.zeros((3, len(r)))
    seen[0, (r >= 4.9) & (r < 5.2)] = False  # a 12 cm kerb at 5 m, its foot unseen
    h[0, r >= 5.0] = 0.12
    seen[1, (r >= 3.0) & (r < 5.0)] = False  # a 25 cm kerb seen 2 m past the last seen ground
    h[1, r >= 4.5] = 0.25
    seen[2, (r >= 3.0) & (r < 4.5)] = False  # 15 cm down, seen 1.5 m on
    h[2, r >= 4.0] = -0.15
    depth, down = steps(h, 0.0, r, 0.08, 0.2, seen, gap_slope=0.1)
    assert depth[0] == pytest.approx(5.1) and not down[0]
    assert depth[1] == pytest.approx(4.9) and not down[1]
    assert depth[2] == pytest.approx(3.0) and down[2]  # where the seen ground ended


def test_the_cells_at_the_edge_of_grass_are_opened_with_it_and_a_bump_further_out_stays():
    """Blades spill into the cells along a meadow's edge, which the meadow test leaves out: their
    bumps are opened away with the grass (MapSettings.grass_edge); a bump two cells out stays."""
    from cad_train.label.static_map import _without_blades

    ground = np.zeros((20, 20))
    meadow = np.zeros((20, 20), bool)
    meadow[:, :8] = True
    ground[10, 8] = 0.12  # the first bare column
    ground[10, 12] = 0.12  # four cells out
    opened, grass = _without_blades(ground, meadow, 3, edge=1)
    assert opened[10, 8] == pytest.approx(0.0) and opened[10, 12] == pytest.approx(0.12)
    assert not grass[10, 8]  # the mask itself stays the meadow's: walkers beside it stay walkers
    assert _without_blades(ground, meadow, 3, edge=0)[0][10, 8] == pytest.approx(0.12)


def test_a_far_grass_cell_takes_its_neighbours_noise_and_a_bare_cell_keeps_its_own():
    """Ground noise (m) per cell: a meadow whose cells spread 6 cm, one far cell in it with three
    returns that spread 5 mm, and a bare cell beside the meadow that spreads 5 mm too."""
    from cad_train.label.static_map import _meadow_noise

    noise = np.full((9, 9), 0.06)
    meadow = np.zeros((9, 9), bool)
    meadow[:, :6] = True
    noise[4, 2] = noise[4, 7] = 0.005
    noise[:, 6:] = 0.005
    out = _meadow_noise(noise, meadow)
    assert out[4, 2] == pytest.approx(0.06)  # the far blades' cell: its band starts with the meadow's
    assert out[4, 7] == pytest.approx(0.005) and out[0, 0] == pytest.approx(0.06)
    noise[0, 0] = 0.0  # a cell with no returns near its floor borrows nothing it would use
    assert _meadow_noise(noise, meadow)[1, 1] == pytest.approx(0.06)


def test_a_person_crossing_leaves_the_static_map_and_stays_in_its_own_frame():
    poses, clouds = synthetic_crossing()
    static = build_static_map(poses, clouds, UGV, 15.0, MapSettings())
    positions = [(6.0, -2.0 + 0.4 * k) for k in range(len(poses))]
    xs, ys = np.array([p[0] for p in positions]), np.array([p[1] for p in positions])
    assert not static.value_at(static.obstacle, xs, ys, False).any()  # no trail of the person
    assert static.dynamic_points > 0
    for k in (2, 7):
        here = static.value_at(static.moving_cells(k), xs, ys, False)
        assert here[k] and here.sum() <= 2  # where it is in frame k, not where it was


def test_a_lone_return_that_moves_blocks_nothing_but_the_person_still_does():
    # A mixed return at the robot's edge lands somewhere else every frame, so carving finds it
    # moving; one return in a cell is noise for movers as it is for the static map.
    poses, clouds = synthetic_crossing()
    rng = np.random.default_rng(0)
    strays = [pose[:3, 3] + [rng.uniform(0.5, 0.9), rng.uniform(-0.3, 0.3), -0.5] for pose in poses]  # 0.3 m up
    clouds = [np.vstack([cloud, stray]) for cloud, stray in zip(clouds, strays, strict=True)]
    static = build_static_map(poses, clouds, UGV, 15.0, MapSettings())
    for k in (2, 7):
        moving = static.moving_cells(k)
        assert not static.value_at(moving, strays[k][:1], strays[k][1:2], False).any()
        assert static.value_at(moving, np.array([6.0]), np.array([-2.0 + 0.4 * k]), False).all()
    xy = np.array(strays)[:, :2]
    assert not static.value_at(static.obstacle, xy[:, 0], xy[:, 1], False).any()


def driving_along_x(frames: int, step: float, height: float) -> list[np.ndarray]:
    """Sensor poses `height` up, `step` m apart along x."""
    poses = [np.eye(4) for _ in range(frames)]
    for k, pose in enumerate(poses):
        pose[:3, 3] = [step * k, 0.0, height]
    return poses


def test_noisy_dense_ground_is_not_an_obstacle_but_a_low_box_on_it_is():
    """A dome's steep beams: hundreds of ground returns per cell with 4 cm of vertical noise, whose
    tail clears the 8 cm step above the cell's 10th percentile; and a 0.25 m box standing on it
    (returns on the faces the sensor sees: its top and the two facing the path)."""
    rng = np.random.default_rng(0)
    poses, clouds = driving_along_x(6, 0.3, 0.6), []
    for pose in poses:
        xy = rng.uniform(-4.0, 4.0, (40_000, 2)) + pose[:2, 3]
        xy = xy[~((xy >= 2.0) & (xy <= 2.4)).all(axis=1)]  # no beam reaches the ground under the box
        ground = np.column_stack([xy, rng.normal(0.0, 0.04, len(xy))])
        u, v, h = rng.uniform(2.0, 2.4, (3, 100)), rng.uniform(2.0, 2.4, (3, 100)), rng.uniform(0.0, 0.25, (2, 100))
        box = np.concatenate([np.column_stack([u[0], v[0], np.full(100, 0.25)]),  # top
                              np.column_stack([u[1], np.full(100, 2.0), h[0]]),  # the face towards y = 0
                              np.column_stack([np.full(100, 2.0), v[2], h[1]])])  # fmt: skip
        clouds.append(np.concatenate([ground, box]))
    static = build_static_map(poses, clouds, UGV, 6.0, MapSettings())
    xs, ys = np.meshgrid(np.arange(-2.0, 1.6, 0.2) + 0.1, np.arange(-1.5, 1.5, 0.2) + 0.1)
    assert not static.value_at(static.obstacle, xs.ravel(), ys.ravel(), False).any()  # the noise
    assert static.value_at(static.obstacle, np.array([2.2]), np.array([2.2]), False).all()  # the box


def test_a_tree_crown_over_a_sidewalk_is_overhead_not_an_obstacle_nor_the_ground():
    """A crown 2.5-4 m up over a 3 x 3 m patch of a sidewalk 0.15 m high: its returns outnumber the
    sidewalk's 20 to 1 there, so the cells' 10th percentile is a leaf. The trunk blocks; the crown
    is far above a 1 m UGV, and the ground under it is the sidewalk's."""
    rng = np.random.default_rng(3)
    poses, clouds = driving_along_x(6, 0.3, 0.7), []
    for pose in poses:
        xy = rng.uniform(-8.0, 8.0, (20_000, 2)) + pose[:2, 3]
        ground = np.column_stack([xy, np.where(xy[:, 1] > 2.0, 0.15, 0.0)])
        crown = np.column_stack([rng.uniform(3.5, 6.5, 6000), rng.uniform(3.5, 6.5, 6000), rng.uniform(2.5, 4.0, 6000)])
        trunk = np.column_stack([rng.normal(5.0, 0.05, 200), rng.normal(5.0, 0.05, 200), rng.uniform(0.15, 2.6, 200)])
        clouds.append(np.concatenate([ground, crown, trunk]))
    static = build_static_map(poses, clouds, UGV, 8.0, MapSettings())
    xs, ys = np.meshgrid(np.arange(3.6, 6.4, 0.2) + 0.1, np.arange(3.6, 6.4, 0.2) + 0.1)
    away = np.hypot(xs - 5.0, ys - 5.0).ravel() > 0.5  # clear of the trunk
    assert not static.value_at(static.obstacle, xs.ravel()[away], ys.ravel()[away], False).any()
    np.testing.assert_allclose(static.height_at(xs.ravel()[away], ys.ravel()[away]), 0.15, atol=0.02)
    assert static.value_at(static.obstacle, np.array([5.0]), np.array([5.0]), False).all()


def field_with_a_rock(material: str, frames: int = 20, height: float = 0.5):
    """A VLP-16 `height` m up driving 2 m along a bare track 2 m wide through a flat field of
    `material`, past a rock 0.5 m square and 0.15 m high 3 m to the side. cad-sim's grass returns
    from blades up to 0.25 m above the ground; its truth is the ground. Returns the poses, the
    clouds (odom frame) and each frame's exact depths."""
    ground = Ground.flat(-20, -20, 20, 20, material=material)
    ground.fill(-20, -1.0, 20, 1.0, 0.0, "other-ground")
    world = World("field", ground, Path(np.array([[-2.0, 0.0], [6.0, 0.0]]), 1.0))
    rock = Primitive("box", 0, 0, 0.0, 0.15, OTHER_OBJECT, hx=0.25, hy=0.25)
    world.add(lambda rng: ("rock", [rock], 0.3, False, 0.0), np.random.default_rng(0), 2.0, 3.0)
    config = SequenceConfig(
        scenario="trail", seed=1, frames=frames, sensor="vlp16", vehicle="ugv", sensor_height=height
    )
    poses, clouds, depths = [], [], []
    for _, _, pose, scan, truth, _ in frame_stream(config, world):
        poses.append(pose)
        clouds.append(scan.points[:, :3].astype(np.float64) @ pose[:3, :3].T + pose[:3, 3])
        depths.append(np.minimum(truth, 10.0))
    return poses, clouds, depths


def test_grass_that_beams_pass_beneath_is_neither_ground_nor_obstacle():
    poses, clouds, _ = field_with_a_rock("grass")
    static = build_static_map(poses, clouds, UGV, 10.0, MapSettings())
    x, y = static.centres()
    field = (np.hypot(x - 1.0, y) < 8.0) & (np.hypot(x - 2.0, y - 3.0) > 0.6)  # clear of the rock
    assert static.porous_points > 0.2 * sum(len(c) for c in clouds)
    seen = field & (static.ground_frames > 0)
    assert np.percentile(np.abs(static.ground[seen]), 90) < 0.05  # the surface, not the blades
    without = build_static_map(poses, clouds, UGV, 10.0, MapSettings(porous=PorousSettings(top=0.0)))
    assert static.obstacle[field].mean() < 0.01 < 0.03 < without.obstacle[field].mean()  # blades blocked there


def test_a_far_blade_that_a_later_sweeps_ring_passed_4_cm_beneath_is_grass_and_ground_noise_is_not():
    """A LiDAR 0.8 m up; its -5 degree ring meets the ground at 9.14 m, and in grass a beam comes
    back early from a blade, here 1.5 m back along the beam, 0.13 m up (cad-sim pulls a grazing
    beam back by up to 1.5 m). Half a metre back, the next sweep's same ring ends on the ground at
    8.64 m and crosses the blade's column 0.087 m up: 4.3 cm beneath the blade. With a margin of
    5 cm that blade stood as a 0.13 m obstacle (the trail's far grass: free directions ending at
    5-13 m); 3 cm, about a LiDAR's range noise, still keeps a ground return 2 cm above the ray
    that skims it."""
    from cad_train.label.porous import RayPasses, porous_points

    down = np.radians(5.0)
    blade = np.array(
        [0.8 / np.tan(down) - 1.5 * np.cos(down), 0.0, 0.8 - (0.8 / np.tan(down) - 1.5 * np.cos(down)) * np.tan(down)]
    )
    noisy_ground = np.array([8.0, 0.0, 0.0])
    origins = [np.array([0.0, 0.0, 0.8]), np.array([-0.5, 0.0, 0.8])]
    clouds = [blade[None, :], np.array([[0.8 / np.tan(down) - 0.5, 0.0, 0.0]])]
    passes = RayPasses(-2.0, -2.0, (14.0, 4.0), origins, clouds, PorousSettings(), 100, 20.0)
    ground_pass = passes.under(noisy_ground[None, :])[0]
    noisy_ground[2] = ground_pass + 0.02
    points = np.stack([blade, noisy_ground])
    under = passes.under(points)
    assert blade[2] - under[0] == pytest.approx(0.043, abs=0.006)
    assert porous_points(points, under, PorousSettings()).tolist() == [True, False]
    assert porous_points(points, under, PorousSettings(below=0.05)).tolist() == [False, False]


def test_blades_that_only_rays_longer_than_the_reliable_range_passed_beneath_are_grass():
    """A strip of blade returns 0.13 m up 11 m out, the ground seen before it and 1.3 m beyond it,
    from a LiDAR 0.8 m up: the rays to the ground beyond, 12.4 m long, cross the strip 4 cm beneath
    the blades. Followed only up to the reliable range (12 m, as until stop 50) they did not count,
    and the blades stood as ground 0.13 m up, a step up the label ended at 10.85 m (the trail's far
    grass); the map follows rays as far as it reaches, and the label runs on past the strip."""
    from cad_train.label.porous import RayPasses

    rng = np.random.default_rng(0)
    ground_x = np.concatenate([rng.uniform(1.0, 10.8, 6000), rng.uniform(12.3, 12.5, 600)])
    ground = np.column_stack([ground_x, rng.uniform(-2.0, 2.0, len(ground_x)), np.zeros(len(ground_x))])
    blades = np.column_stack([rng.uniform(11.0, 11.2, 400), rng.uniform(-1.0, 1.0, 400), np.full(400, 0.13)])
    poses = driving_along_x(3, 0.05, 0.8)
    clouds = [np.concatenate([ground, blades]) + pose[:3, 3] * [1, 1, 0] for pose in poses]
    static = build_static_map(poses, clouds, UGV, 15.0, MapSettings())
    grid = GridSpec(radius=15.0, num_directions=384)
    ahead = int(np.argmin(np.abs(grid.direction_angles())))
    label = label_frame(static, poses[-1], grid, UGV, Mount(height=0.8))
    assert label.depths[ahead] > 12.0  # on past the strip (its blades stood as a 0.13 m step up at 11 m)
    ys = np.arange(-0.9, 1.0, 0.2)
    strip = np.column_stack([np.full(len(ys), 11.1), ys, np.zeros(len(ys))])
    origins = [pose[:3, 3] for pose in poses]
    short = RayPasses(-6.0, -6.0, (24.0, 12.0), origins, clouds, PorousSettings(), 20_000, 12.0)
    long = RayPasses(-6.0, -6.0, (24.0, 12.0), origins, clouds, PorousSettings(), 20_000, 17.0)
    assert np.isinf(short.under(strip)).all() and (long.under(strip) < 0.13 - 0.03).all()


def test_the_rays_tails_are_sampled_as_a_grid_as_wide_as_the_longest_tail_would_sample_them():
    """The ragged samples of porous.lowest_passes against the dense grid they replaced: the same
    (ray, distance) pairs in the same order, bit for bit."""
    from cad_train.label.porous import STEP, _tail_samples

    rng = np.random.default_rng(0)
    length = rng.uniform(0.2, 12.0, 3000)
    tail = np.minimum(rng.uniform(0.0, 12.0, 3000), length)
    grid = (length - tail)[:, None] + np.arange(int(np.ceil(tail.max() / STEP)) + 1)[None, :] * STEP
    kept = grid < length[:, None] - 0.3
    ray, d = _tail_samples(length, tail, 0.3)
    assert np.array_equal(ray, np.nonzero(kept)[0]) and np.array_equal(d, grid[kept])
    assert len(d) < 0.5 * grid.size


def test_a_beam_over_a_floor_no_return_reached_is_not_the_ground_where_rays_passed_beneath_it():
    """A rack's beam 1.3 m up over a 1 m strip of floor that returned nothing (the loading dock's
    racks), 8-9 m out, where a LiDAR 0.5 m up grazes the floor (under 4 degrees: no void), the
    floor seen before and beyond it: rays to the floor beyond pass under the beam, so its returns
    are no ground; the strip is filled from the floor around and the way ahead is free (the UGV is
    1 m tall). Without the rule the beam stood as ground 1.3 m up and blocked. (Nearer, beams
    that meet the floor steeply found the strip empty: a hole, whatever hangs above it.)"""
    xs, ys = np.meshgrid(np.arange(1.0, 12.0, 0.05), np.arange(-3.0, 3.0, 0.05))
    strip = (xs >= 8.0) & (xs < 9.0)
    floor = np.column_stack([xs[~strip], ys[~strip], np.zeros((~strip).sum())])
    beam = np.column_stack([xs[strip], ys[strip], np.full(strip.sum(), 1.3)])
    poses, clouds = [], []
    for x in np.linspace(-1.0, 0.0, 6):
        pose = np.eye(4)
        pose[:3, 3] = (x, 0.0, 0.5)
        poses.append(pose)
        clouds.append(np.concatenate([floor, beam]))
    grid = GridSpec(radius=10.0, num_directions=384)
    ahead = int(np.argmin(np.abs(grid.direction_angles())))

    robot = UGV.with_sensor_height(0.5)

    def border(settings: MapSettings) -> float:
        static = build_static_map(poses, clouds, robot, 10.0, settings)
        return float(label_frame(static, poses[-1], grid, robot, Mount(height=0.5)).depths[ahead])

    assert border(MapSettings()) == pytest.approx(10.0)
    # a step up at the beam with this rule off and the undersides' rule too (below: it frees the beam alone)
    assert border(MapSettings(overhead_above=None, underside_reach=0.0)) == pytest.approx(8.0, abs=0.2)


def test_a_racks_loads_seen_from_below_are_not_the_ground_and_a_ramp_above_the_sensor_is():
    """A rack's loads 1.6 m up over a 1.1 m strip of floor 8-9.1 m out that no return reached, and
    no ray passing beneath them (overhead_above off): every cell of the strip holds only the loads'
    undersides, seen from a LiDAR 0.5 m up, so each one's neighbours were loads too. They are no
    ground: the way ahead runs under them (the UGV is 1 m tall); with the rule off it ends at the
    strip. A ramp rising 20% to 1.6 m, above the sensor too, keeps its ground."""
    xs, ys = np.meshgrid(np.arange(1.0, 12.0, 0.05), np.arange(-3.0, 3.0, 0.05))
    strip = (xs >= 8.0) & (xs < 9.1)
    floor = np.column_stack([xs[~strip], ys[~strip], np.zeros((~strip).sum())])
    loads = np.column_stack([xs[strip], ys[strip], np.full(strip.sum(), 1.6)])
    ramp = np.column_stack([xs.ravel(), ys.ravel() - 8.0, np.clip(0.2 * (xs.ravel() - 4.0), 0.0, None)])
    poses, clouds = [], []
    for x in np.linspace(-1.0, 0.0, 6):
        pose = np.eye(4)
        pose[:3, 3] = (x, 0.0, 0.5)
        poses.append(pose)
        clouds.append(np.concatenate([floor, loads, ramp]))
    grid = GridSpec(radius=10.0, num_directions=384)
    ahead = int(np.argmin(np.abs(grid.direction_angles())))
    robot = UGV.with_sensor_height(0.5)

    def mapped(settings: MapSettings):
        static = build_static_map(poses, clouds, robot, 10.0, settings)
        return static, float(label_frame(static, poses[-1], grid, robot, Mount(height=0.5)).depths[ahead])

    static, border = mapped(MapSettings(overhead_above=None))
    assert border == pytest.approx(10.0)
    np.testing.assert_allclose(static.height_at(np.array([8.3, 8.55, 8.9]), np.zeros(3)), 0.0, atol=0.02)
    along = np.arange(5.1, 10.0, 0.4)
    np.testing.assert_allclose(static.height_at(along, np.full(len(along), -8.0)), 0.2 * (along - 4.0), atol=0.06)
    assert mapped(MapSettings(overhead_above=None, underside_reach=0.0))[1] == pytest.approx(8.0, abs=0.2)


def test_a_low_rock_on_bare_ground_keeps_its_step_where_grass_is_opened_away():
    """The rock's top is taken for ground (its cells are all rock), a patch 0.15 m above the field:
    a step. The opening that takes blades out of the grass would take it out too."""
    poses, clouds, depths = field_with_a_rock("other-ground")
    static = build_static_map(poses, clouds, UGV, 10.0, MapSettings())
    grid = GridSpec(radius=10.0, num_directions=384)
    right = [np.abs(label_frame(static, poses[k], grid, UGV, Mount(height=0.5), k).depths - depths[k]) <= 0.5
             for k in (0, 10)]  # fmt: skip
    at_the_rock = [d < 9.5 for k, d in enumerate(depths) if k in (0, 10)]
    assert np.concatenate(right)[np.concatenate(at_the_rock)].mean() > 0.7
    assert np.concatenate(right).mean() > 0.95


def test_in_grass_a_step_must_clear_the_blades_noise_elsewhere_the_step_height():
    """A 0.2 m map: seen ground at 0 m with a 0.1 m bump at 3 m (blades a few returns left) and a
    0.2 m bank from 6 m. In grass the bump is noise (MapSettings.grass_step_margin), the bank a
    step; on bare ground the bump is a step (0.1 m > the UGV's 0.08 m)."""
    from cad_train.label.static_map import StaticMap

    n = 100
    x, _ = np.meshgrid((np.arange(n) + 0.5) * 0.2 - 10.0, np.arange(n))
    ground = np.where((x > 3.0) & (x < 3.2), 0.1, 0.0) + np.where(x > 6.0, 0.2, 0.0)
    seen = np.ones((n, n), np.int32) * 5
    pose = np.eye(4)
    pose[2, 3] = 0.5
    grid = GridSpec(radius=10.0, num_directions=384)

    def ahead(grass: bool, margin: float) -> float:
        m = StaticMap(-10.0, -10.0, 0.2, ground, np.zeros((n, n), bool), seen, seen * 0, seen,
                      grass=np.full((n, n), grass), grass_step_margin=margin)  # fmt: skip
        angles = grid.direction_angles()
        k = int(np.argmin(np.abs(angles)))
        return float(label_frame(m, pose, grid, UGV, Mount(height=0.5)).depths[k])

    assert MapSettings().grass_step_margin == pytest.approx(0.04)
    assert ahead(grass=True, margin=0.04) == pytest.approx(5.9, abs=0.11)  # the bank, not the blades
    assert ahead(grass=True, margin=0.0) == pytest.approx(2.9, abs=0.11)
    assert ahead(grass=False, margin=0.04) == pytest.approx(2.9, abs=0.11)  # bare ground: the bump blocks


def test_a_roof_sensors_blind_ring_around_where_the_vehicle_stood_is_ground_not_a_void():
    """A car's roof LiDAR 2 m up sees no ground within 6.5 m (the roof hides it) and drives 0.25 m a
    frame: seen ground cannot enclose that disk from both sides, and a void there would put a drop
    at the car's wheels. It is the blind ring (no frame's beams reach it), so it takes the plane of
    the seen ground around it; only cells beyond the last return stay voids."""
    rng = np.random.default_rng(2)
    poses, clouds = driving_along_x(3, 0.25, 2.0), []
    for pose in poses:
        xy = rng.uniform(-12.0, 12.0, (60_000, 2)) + pose[:2, 3]
        seen = np.hypot(xy[:, 0] - pose[0, 3], xy[:, 1]) > 6.5
        clouds.append(np.column_stack([xy[seen], np.zeros(seen.sum())]))
    static = build_static_map(poses, clouds, UGV, 15.0, MapSettings())
    ring = np.array([[x, y] for x in np.arange(-4.5, 4.6, 0.5) for y in np.arange(-4.5, 4.6, 0.5)])  # within 6.4 m
    heights = static.height_at(ring[:, 0], ring[:, 1])
    assert np.isfinite(heights).all() and np.abs(heights).max() < 0.05
    assert np.isnan(static.height_at(np.array([13.0]), np.array([0.0]))).all()  # beyond the last return


def sixteen_beams(top: float = 0.0) -> np.ndarray:
    """Unit vectors of a 16-ring LiDAR's beams in its own axes: rings every 2 degrees from -15 up
    to `top`, every 0.4 degrees of azimuth."""
    elevations = np.radians(np.arange(-15.0, top, 2.0))
    azimuths = np.radians(np.arange(-180.0, 180.0, 0.4))
    e, a = (grid.ravel() for grid in np.meshgrid(elevations, azimuths))
    return np.column_stack([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])


def ringed_ground(poses: list[np.ndarray], hole) -> list[np.ndarray]:
    """Flat ground returns (z = 0) of a spinning LiDAR at each pose: beams in its own axes every
    degree from -30 to -12 degrees and every 0.1 degree up to +15 (rings 0.3 m apart at 10 m from a
    level one), every 0.5 degrees of azimuth, out to 30 m; none from inside `hole(x, y)`."""
    elevations = np.radians(np.concatenate([np.arange(-30.0, -12.0, 1.0), np.arange(-12.0, 15.0, 0.1)]))
    azimuths = np.radians(np.arange(-180.0, 180.0, 0.5))
    e, a = (grid.ravel() for grid in np.meshgrid(elevations, azimuths))
    beams = np.column_stack([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
    clouds = []
    for pose in poses:
        world = beams @ pose[:3, :3].T
        down = world[:, 2] < 0
        hits = pose[:3, 3] + world[down] * (pose[2, 3] / -world[down, 2])[:, None]
        hits = hits[np.hypot(*(hits[:, :2] - pose[:2, 3]).T) < 30.0]
        clouds.append(hits[~hole(hits[:, 0], hits[:, 1])])
    return clouds


@pytest.mark.parametrize("near, pitch", [(True, 0.0), (False, 0.0), (True, 6.0), (True, 15.0)])
def test_a_patch_with_no_returns_is_a_void_only_where_beams_meet_the_ground_steeply(near, pitch):
    """A LiDAR 0.5 m up drives towards a patch that returns nothing (water, or dark asphalt). From
    3-4 m its beams meet the ground 7-9 degrees down, and a patch they found empty is a void. From
    9.5-11.5 m they graze it at 2.5-3 degrees, where dark ground returns too little light (the QT64
    street study's sidewalks at 10-12 m read as voids): that patch says nothing, unless the rule is
    turned off (void_depression 0). The angle is the ground's, not the LiDAR's: pitched 6 degrees
    down, it finds the near patch as a level one does (in its own axes the patch lies 1-3.5
    degrees down, under the rule's 4)."""
    start, end = (3.0, 4.0) if near else (9.5, 11.5)
    poses = driving_along_x(5, 0.05, 0.5)
    p = np.radians(pitch)
    for pose in poses:  # Ry(pitch): its x axis points down ahead
        pose[:3, :3] = [[np.cos(p), 0.0, np.sin(p)], [0.0, 1.0, 0.0], [-np.sin(p), 0.0, np.cos(p)]]
    clouds = ringed_ground(poses, lambda x, y: (x >= start) & (x <= end) & (np.abs(y) <= 1.0))
    inside = (np.array([end - 0.6]), np.array([0.0]))
    robot = UGV.with_sensor_height(0.5)
    for depression, void in ((MapSettings().void_depression, near), (0.0, True)):
        static = build_static_map(poses, clouds, robot, 15.0, MapSettings(void_depression=depression))
        assert np.isnan(static.height_at(*inside)).all() == void
        label = label_frame(static, poses[0], GridSpec(radius=15.0, num_directions=384), robot, Mount(0.5, 0.0, pitch))
        ahead = label.depths[192]  # the direction straight ahead: a drop within the patch, or free
        assert (start - 0.3 <= ahead < end) if void else ahead == 15.0


def test_the_gap_between_two_rings_on_ground_falling_away_is_unseen_ground_not_a_void():
    """A 16-beam LiDAR 0.8 m up (rings every 2 degrees from -15 to -1) over ground falling 1.5%
    ahead: its -7 and -5 degree rings meet the ground at 7.4 and 11.0 m, and nothing between them
    returns. A beam would meet that gap's ground at the height of the seen ground around it; taken
    at the robot's own level instead, the -5 degree ring seemed to aim at 9.1 m, and the gap was
    looked at, found empty and called a void (the park VLP-16: free directions ending at 6-9 m)."""
    slope, height = 0.015, 0.8
    poses = driving_along_x(5, 0.05, height)
    beams = sixteen_beams()
    clouds = []
    for pose in poses:  # ground z = -slope * max(x, 0) - height of the level beneath the sensor
        o = pose[:3, 3] - [0.0, 0.0, height]
        t = height / (-beams[:, 2] - slope * np.maximum(beams[:, 0], 0.0))  # flat behind, falling ahead
        hit = o + [0.0, 0.0, height] + beams * t[:, None]
        keep = (t > 0) & (np.hypot(hit[:, 0] - o[0], hit[:, 1] - o[1]) < 16.0)
        clouds.append(hit[keep])
    robot = UGV.with_sensor_height(height)
    static = build_static_map(poses, clouds, robot, 15.0, MapSettings())
    gap = (np.array([8.5, 9.1, 9.7]), np.zeros(3))
    assert np.isfinite(static.height_at(*gap)).all()  # filled in from the rings either side
    label = label_frame(static, poses[0], GridSpec(radius=15.0, num_directions=384), robot, Mount(height))
    assert label.depths[192] > 10.5  # straight ahead: past the gap, to the last seen ground


def level_rings(poses: list[np.ndarray], beams: np.ndarray, height: float, empty=None) -> list[np.ndarray]:
    """Returns of `beams` (sensor axes) on level ground `height` below each pose, out to 30 m; none
    from where `empty(x, y)` (water)."""
    clouds = []
    for pose in poses:
        down = beams[beams[:, 2] < 0]
        hits = pose[:3, 3] + down * (height / -down[:, 2])[:, None]
        keep = np.hypot(*(hits[:, :2] - pose[:2, 3]).T) < 30.0
        if empty is not None:
            keep &= ~empty(hits[:, 0], hits[:, 1])
        clouds.append(hits[keep])
    return clouds


@pytest.mark.parametrize("unpassed_fill_cells, free_ahead", [(MapSettings().unpassed_fill_cells, True), (0, False)])
def test_ground_between_two_far_rings_that_no_beam_pointed_at_is_filled_in(unpassed_fill_cells, free_ahead):
    """A 16-beam LiDAR 0.8 m up drives 0.5 m over level ground: its -5 and -3 degree rings meet the
    ground 9.1-9.6 and 15.3-15.8 m ahead, and no beam points between them. Seen ground encloses that
    5.6 m gap, wider than fill_cells (4 m) reaches from each side: the cells near the -5 degree
    ring had stayed a void, and every direction ended there (the park VLP-16, where the grass fell
    away and the -3 degree ring met it at 19 m). The way over that ground is a guess, not trusted:
    a drop in the gap would look the same (the loading dock's edge)."""
    height = 0.8
    poses = driving_along_x(11, 0.05, height)
    clouds = level_rings(poses, sixteen_beams(), height)
    robot = UGV.with_sensor_height(height)
    settings = MapSettings(unpassed_fill_cells=unpassed_fill_cells)
    static = build_static_map(poses, clouds, robot, 15.0, settings)
    near_the_ring = (np.array([10.1, 10.7]), np.zeros(2))
    assert np.isfinite(static.height_at(*near_the_ring)).all() == free_ahead
    label = label_frame(static, poses[0], GridSpec(radius=15.0, num_directions=384), robot, Mount(height))
    ahead = label.depths[192]
    assert ahead == 15.0 if free_ahead else ahead < 10.5
    assert label.confidence[192] <= autolabel_module.GUESSED_CONFIDENCE < TRUSTED


@pytest.mark.parametrize("far_ground, free_ahead", [(MapSettings().far_ground, True), (0.0, False)])
def test_ground_returns_beyond_the_map_enclose_the_gap_before_them(far_ground, free_ahead):
    """The same drive labelled out to 10 m: the map reaches 12.5 m, and the -3 degree ring's returns
    15.3-15.8 m ahead lie beyond it. They still enclose the gap after the -5 degree ring (9.6 m), so
    the way ahead is free to 10 m; without them the gap is a void the way ends at."""
    height = 0.8
    poses = driving_along_x(11, 0.05, height)
    clouds = level_rings(poses, sixteen_beams(), height)
    robot = UGV.with_sensor_height(height)
    static = build_static_map(poses, clouds, robot, 10.0, MapSettings(far_ground=far_ground))
    label = label_frame(static, poses[0], GridSpec(radius=10.0, num_directions=384), robot, Mount(height))
    assert (label.depths[192] == 10.0) == free_ahead
    assert label.depths[192] > 9.4


def test_water_that_a_beam_pointed_at_is_not_filled_in_with_the_unseen_ground_around_it():
    """The same drive with a ring at -4 degrees too (11.4-11.9 m ahead), over a pool 11-13 m ahead
    that returns nothing: the ring pointed at the pool and found it empty, so the pool stays
    without ground, and the way ahead ends at it, though the unseen ground before it is filled in."""
    height = 0.8
    poses = driving_along_x(11, 0.05, height)
    e, a = np.radians(-4.0), np.radians(np.arange(-180.0, 180.0, 0.4))
    ring = np.column_stack([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.full(len(a), np.sin(e))])
    clouds = level_rings(
        poses, np.vstack([sixteen_beams(), ring]), height, lambda x, y: (x >= 11.0) & (x <= 13.0) & (np.abs(y) <= 3.0)
    )
    robot = UGV.with_sensor_height(height)
    static = build_static_map(poses, clouds, robot, 15.0, MapSettings())
    assert np.isnan(static.height_at(np.array([11.7]), np.zeros(1))).all()
    label = label_frame(static, poses[0], GridSpec(radius=15.0, num_directions=384), robot, Mount(height))
    assert 10.5 <= label.depths[192] <= 11.9


def test_beams_that_cross_a_stairwells_edge_go_on_past_it_and_a_rings_outer_edge_returns_before_it(monkeypatch):
    """A 16-beam LiDAR 0.8 m up (rings every 2 degrees from -15 to -1) drives 1 m towards a
    stairwell 9.95 m ahead whose stairs descend away faster than any beam: no return comes from it.
    The -5 degree ring (9.1 m) crosses the top step by a strip a cell or two wide; its beams there
    went on with no return, so they passed the strip. Behind the robot the same ring's outer edge
    was looked at too (the elevations' tolerance), but the ring's own returns lie just before it."""
    height, edge = 0.8, 9.95
    poses = driving_along_x(21, 0.05, height)
    beams = sixteen_beams()
    clouds = []
    for pose in poses:
        hits = pose[:3, 3] + beams * (height / -beams[:, 2])[:, None]
        over_the_stairs = (hits[:, 0] >= edge) & (hits[:, 0] <= edge + 3.4) & (np.abs(hits[:, 1]) <= 1.2)
        clouds.append(hits[(np.hypot(*(hits[:, :2] - pose[:2, 3]).T) < 30.0) & ~over_the_stairs])
    seen = {}
    edge_voids = static_map_module._edge_voids

    def keep(ground, passed):
        seen["passed"] = passed
        return edge_voids(ground, passed)

    monkeypatch.setattr(static_map_module, "_edge_voids", keep)
    static = build_static_map(poses, clouds, UGV.with_sensor_height(height), 15.0, MapSettings())
    row, col, _ = static.cells(np.array([10.1, 10.3, -9.3]), np.zeros(3))
    looked, passed = static.looked[row, col], seen["passed"][row, col]
    assert (passed[:2] >= static_map_module.VOID_LOOKS).all()  # the strip past the top step
    assert looked[2] >= static_map_module.VOID_LOOKS and passed[2] == 0  # the ring's outer edge behind
    assert np.isnan(static.height_at(np.array([10.1]), np.zeros(1))).all()  # a void: not filled in


def test_a_strip_that_beams_went_on_past_beside_unseen_ground_is_a_void_a_dropout_among_seen_ground_is_not():
    """A map of seen floor (columns 0-3) and ground no frame saw (columns 5 on): column 4, looked at
    in five frames, is a void of the edge rule when the beams went on past it, and not when they
    returned just before it (a ring's edge), nor for the 3 x 3 rule alone. A single cell among seen
    floor that beams passed stays a dropout."""
    ground = np.full((12, 12), np.nan)
    ground[:, :4] = 0.0
    ground[6, 2] = np.nan  # a dropout
    looked = np.zeros((12, 12), np.int32)
    looked[:, 4] = looked[6, 2] = 5
    strip = np.zeros((12, 12), bool)
    strip[:, 4] = True
    assert (static_map_module._edge_voids(ground, looked) == strip).all()
    assert not static_map_module._edge_voids(ground, np.zeros_like(looked)).any()
    assert not static_map_module._voids(ground, looked).any()


def test_returns_that_move_with_the_sensor_are_its_own():
    """Points fixed in the sensor's frame (a bracket, mixed returns at the body's edge) while the
    world and the flat ground below go by: the first are the robot's, the others are not."""
    rng = np.random.default_rng(1)
    bracket = np.column_stack([rng.uniform(0.3, 0.4, (50, 2)), rng.uniform(-0.3, -0.2, 50), np.ones(50)])[
        :, [0, 1, 2, 3]
    ]
    scans = []
    for k in range(10):
        ground = np.column_stack([rng.uniform(-1.4, 1.4, (400, 2)), np.full(400, -0.6), np.ones(400)])
        post = np.array([[1.2 - 0.3 * k, 0.5, -0.2, 1.0]])  # a world point going by
        scans.append(np.concatenate([bracket, ground, post]).astype(np.float32))
    own = autolabel_module._moving_with_the_sensor(scans, 1.5, 0.2, -0.6 + autolabel_module.SELF_FLOOR)
    for mask in own:
        assert mask[:50].all() and not mask[50:].any()


def test_a_recording_that_does_not_move_is_refused(tmp_path):
    config = SequenceConfig(scenario="street", seed=3, frames=3, sensor="vlp16", sequence="s")
    folder = generate_sequence(config, tmp_path / "data")
    first = (folder / "poses.txt").read_text().splitlines()[0]
    (folder / "poses.txt").write_text(f"{first}\n" * 3)  # a robot standing still
    with pytest.raises(ValueError, match="moves 0.00 m"):
        autolabel(Sequence(folder), tmp_path / "auto", UGV, AutolabelSettings())
    assert not (tmp_path / "auto").exists()


def test_an_existing_output_is_refused_and_a_failure_writes_nothing(street, tmp_path, monkeypatch):
    recording, _ = street
    (tmp_path / "taken").mkdir()
    with pytest.raises(FileExistsError, match="--overwrite"):
        autolabel(recording, tmp_path / "taken", UGV, AutolabelSettings())
    with pytest.raises(ValueError, match="not into it"):
        autolabel(recording, recording.path / "labels_here", UGV, AutolabelSettings())

    def broken(*args, **kwargs):
        raise RuntimeError("disk full")

    monkeypatch.setattr(autolabel_module, "label_frame", broken)
    with pytest.raises(RuntimeError, match="disk full"):
        autolabel(recording, tmp_path / "half", UGV, AutolabelSettings())
    assert sorted(p.name for p in tmp_path.iterdir()) == ["taken"]  # no output, no partial folder


def test_the_command_refuses_in_one_line(tmp_path):
    (tmp_path / "notes.txt").write_text("not a recording")
    for args in (["autolabel", str(tmp_path / "notes.txt"), "--out", str(tmp_path / "a")],
                 ["autolabel", str(tmp_path / "missing"), "--out", str(tmp_path / "b")]):  # fmt: skip
        out = subprocess.run([*CLI, *args], capture_output=True, text=True)
        assert out.returncode == 2 and "Traceback" not in out.stderr
        assert len(out.stderr.strip().splitlines()) == 1 and "error:" in out.stderr


def test_the_hand_labelled_real_os1_128_frames_agree_with_the_hand_labels(tmp_path):
    """Three real frames from a car's roof (0.5 m of travel; the roof hides the road within 5 m):
    measured 79.1% within 0.5 m of the hand labels on observable directions, 92.9% where the
    labeller is sure, 31.3% abstained (tools/autolabel_check.py); before the blind ring took the
    plane of the ground around it, 0%: every direction a drop at the car's wheels."""
    scores = real_agreement(tmp_path / "os1_128")
    assert scores["observable"] >= 0.75 and scores["trusted"] >= 0.88 and scores["abstain"] <= 0.4


def test_the_ground_the_vehicle_stood_on_is_drivable_whatever_returns_its_body_left_there():
    """A robot driving 0.1 m a frame over flat open ground, its sensor 0.7 m up, with returns of its
    own body 0.55-0.65 m up within 0.3 m ahead of the sensor that the self filter left (a corridor
    recording had them, fewer than a fifth of the frames per voxel). They made the only points of
    the cells along its path, whose 10th percentile was then ground 0.6 m up: every direction ended
    at a step down at the robot. Three rules keep that ground at the wheels' height: the vehicle
    stood there (`_path_ground`, footprint 0.25 m), returns nearer than the blind ring are no
    ground (since stop 43), and returns that rays passed beneath are no ground (since stop 44).
    Each holds alone: the ground under the path is 0 with the footprint rule and without it, with
    the ring rule off too, and with all three off it stands 0.6 m up."""
    rng = np.random.default_rng(4)
    poses, clouds = driving_along_x(12, 0.1, 0.7), []
    for pose in poses:
        xy = rng.uniform(-8.0, 8.0, (30_000, 2)) + pose[:2, 3]
        xy = xy[np.hypot(xy[:, 0] - pose[0, 3], xy[:, 1]) > 1.2]  # the blind ring
        ground = np.column_stack([xy, np.zeros(len(xy))])
        body = np.column_stack([pose[0, 3] + rng.uniform(0.0, 0.3, 60), rng.uniform(-0.15, 0.15, 60),
                                rng.uniform(0.55, 0.65, 60)])  # fmt: skip
        clouds.append(np.concatenate([ground, body]))
    vehicle = UGV.with_sensor_height(0.7)
    under = (np.array([0.65]), np.array([0.0]))
    for footprint in (MapSettings().footprint, 0.0):
        static = build_static_map(poses, clouds, vehicle, 6.0, MapSettings(footprint=footprint))
        assert np.abs(static.height_at(*under)).max() < 0.05, footprint
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(static_map_module, "_in_blind_ring", lambda pose, cloud, blind: np.zeros(len(cloud), bool))
        static = build_static_map(poses, clouds, vehicle, 6.0, MapSettings(footprint=0.0))
        assert np.abs(static.height_at(*under)).max() < 0.05  # rays to the ground passed beneath them
        static = build_static_map(poses, clouds, vehicle, 6.0, MapSettings(footprint=0.0, overhead_above=None))
        assert static.height_at(*under).max() > 0.5


def ringed_scene(poses: list[np.ndarray], boxes_of) -> list[np.ndarray]:
    """Returns of a 16-ring LiDAR (-15 to +15 degrees, 0.2 degrees of azimuth) at each pose, cast on
    flat ground (z = 0) and on the axis-aligned boxes `boxes_of(k)` gives for frame k ((lo, hi)
    corners); beams that meet nothing within 30 m, the sky, return nothing."""
    e, a = (g.ravel() for g in np.meshgrid(np.radians(np.linspace(-15, 15, 16)), np.radians(np.arange(-180, 180, 0.2))))
    beams = np.column_stack([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
    clouds = []
    for k, pose in enumerate(poses):
        d, o = beams @ pose[:3, :3].T, pose[:3, 3]
        t = np.where(d[:, 2] < 0, -o[2] / np.minimum(d[:, 2], -1e-9), np.inf)
        for lo, hi in boxes_of(k):  # the slab test
            with np.errstate(divide="ignore", invalid="ignore"):
                t1, t2 = (np.asarray(lo) - o) / d, (np.asarray(hi) - o) / d
            near, far = np.nanmax(np.minimum(t1, t2), axis=1), np.nanmin(np.maximum(t1, t2), axis=1)
            t = np.where((near <= far) & (near > 0) & (near < t), near, t)
        hit = t < 30.0
        clouds.append(o + d[hit] * t[hit, None])
    return clouds


@pytest.mark.parametrize("carve_missing", [True, False])
def test_a_walker_keeping_pace_beside_the_robot_leaves_no_trail_where_its_beams_met_only_the_sky(carve_missing):
    """A robot drives 0.5 m a frame on open ground; a walker keeps pace 2 m to its left, and a bin
    stands still 2 m to its right. No return lies beyond the walker's old cells at its height, only
    beams into the sky that returned nothing: counted as rays that passed (`beams.missing_rays`),
    they carve the trail; counted as nothing, the walker stays in the static map as a wall along
    the robot's path (the QT64 pool's largest error class). The bin stays either way. The grass
    test is off: rays to the ground beyond pass beneath the walker's knees, and a cell it filled in
    one frame of twelve would leave as blades do. So is the lasting test, which takes such a cell
    out on its own (since stop 46): this test is of carving."""
    poses = driving_along_x(12, 0.5, 0.5)
    bin_box = ((6.0, -2.3, 0.0), (6.4, -1.7, 1.0))

    def boxes(k):
        x = 0.5 * k
        return [((x - 0.25, 1.75, 0.0), (x + 0.25, 2.25, 1.8)), bin_box]

    settings = MapSettings(carve_missing=carve_missing, porous=PorousSettings(top=0.0), lasting_share=0.0)
    static = build_static_map(poses, ringed_scene(poses, boxes), UGV, 15.0, settings)
    trail = static.value_at(static.obstacle, np.arange(1.0, 4.5, 0.5), np.full(7, 1.7), False)  # its near face
    assert (not trail.any()) if carve_missing else trail.all()
    assert static.value_at(static.obstacle, np.array([6.2]), np.array([-2.0]), False).all()
    if carve_missing:
        assert static.value_at(static.moving_cells(8), np.array([4.0]), np.array([1.7]), False).all()  # its near face


def test_the_beams_that_returned_nothing_are_the_upward_ones_in_sectors_the_frame_scanned():
    """A level 16-ring LiDAR 0.5 m up, a 5 m wide wall 5 m ahead: its rings at +3 to +15 degrees
    returned nothing in every 1-degree sector but the wall's 53 degrees; the ring at +1 degree rises
    less than the 2 degrees asked. Pitched 10 degrees down, the rings behind it rise and those
    ahead sink."""
    from cad_train.label.beams import missing_rays

    wall = [((5.0, -2.5, 0.0), (5.2, 2.5, 6.0))]
    level = np.eye(4)
    level[2, 3] = 0.5
    rays = missing_rays(level, ringed_scene([level], lambda k: wall)[0])
    yaw = np.degrees(np.arctan2(rays[:, 1], rays[:, 0]))
    assert len(rays) == 7 * (360 - 54) and not (np.abs(yaw) < 26).any()
    assert np.degrees(np.arcsin(rays[:, 2])).min() > 2.0
    pitched = level.copy()
    p = np.radians(10.0)
    pitched[:3, :3] = [[np.cos(p), 0.0, np.sin(p)], [0.0, 1.0, 0.0], [-np.sin(p), 0.0, np.cos(p)]]
    tilted = missing_rays(pitched, ringed_scene([pitched], lambda k: wall)[0])
    yaw = np.degrees(np.arctan2(tilted[:, 1], tilted[:, 0]))
    # a ring at e degrees rises about e - 10 cos(yaw) degrees: 12 rings behind, 7 abeam, 4 at 45 degrees
    for heading, rings in ((-179.5, 12), (-90.5, 7), (90.5, 7), (45.5, 4)):
        assert np.sum(np.abs(yaw - heading) < 0.5) == rings
    assert np.degrees(np.arcsin(tilted[:, 2])).min() >= 2.0


def test_a_walker_crossing_behind_the_robot_inside_its_blind_ring_is_not_the_ground():
    """A robot 0.9 m up drives 0.1 m a frame; from frame 15 a walker crosses its path 1 m behind
    the sensor's start, 0.5-1.5 m behind the robot, where the lowest ring (-15 degrees) never
    reaches the ground from any pose of the recording. No frame saw the ground there, and the
    walker's lowest returns had stood as ground 0.5-1 m up (the loading-dock pool's robots ended
    their labels at that step behind them). Returns nearer than the blind ring are not ground: the
    map keeps the floor's height there, and the last frame's label has no step behind the robot."""
    poses = driving_along_x(30, 0.1, 0.9)

    def boxes(k):
        if k < 15:
            return []
        y = -2.0 + 0.3 * (k - 15)
        return [((0.8, y - 0.25, 0.0), (1.2, y + 0.25, 1.8))]

    robot = UGV.with_sensor_height(0.9)
    static = build_static_map(poses, ringed_scene(poses, boxes), robot, 15.0, MapSettings())
    heights = static.height_at(np.full(5, 1.0), np.linspace(-1.0, 1.0, 5))
    assert np.nanmax(np.abs(heights)) < 0.05
    label = label_frame(static, poses[-1], GridSpec(radius=15.0, num_directions=384), robot, Mount(0.9), len(poses) - 1)
    assert label.depths[0] > 2.5  # straight behind: no step where the walker crossed


def test_a_wall_ends_a_grazing_ray_at_its_face_not_at_the_edge_of_the_cell_its_noise_spills_into():
    """A wall along x whose face lies on a cell edge of the map, its returns 2 cm noisy across it:
    half of them fall in the nearer cell. A ray at 8-20 degrees to the wall meets the face where
    the exact truth does; entering the nearer cell, it would stop 0.2 m laterally early, 0.6-1.4 m
    along the ray."""
    rng = np.random.default_rng(0)
    poses = driving_along_x(8, 0.3, 0.8)
    probe = build_static_map(poses, [np.zeros((1, 3))] * len(poses), UGV, 12.0, MapSettings())
    face = probe.y0 + probe.cell * round((1.6 - probe.y0) / probe.cell)  # a cell edge near y = 1.6
    gx, gy = np.meshgrid(np.arange(-12.0, 15.0, 0.1), np.arange(-12.0, face, 0.1))
    ground = np.stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)], 1)
    wx, wz = np.meshgrid(np.arange(-12.0, 15.0, 0.05), np.arange(0.0, 2.0, 0.1))
    wall = np.stack([wx.ravel(), face + rng.normal(0.0, 0.02, wx.size), wz.ravel()], 1)
    static = build_static_map(poses, [np.concatenate([ground, wall])] * len(poses), UGV, 12.0, MapSettings())
    grid = GridSpec(radius=12.0, num_directions=384)
    angles = grid.direction_angles()
    pose = poses[4]
    label = label_frame(static, pose, grid, UGV, Mount(height=0.8))
    grazing = (angles > np.radians(8)) & (angles < np.radians(20))
    truth = (face - pose[1, 3]) / np.sin(angles[grazing])
    lateral = (truth - label.depths[grazing]) * np.sin(angles[grazing])
    assert np.abs(lateral).max() < 0.06  # within the returns' noise of the face
    assert (np.abs(label.depths[grazing] - truth) <= 0.5).all()


def test_a_ray_passing_beside_a_walker_goes_on_and_one_through_it_stops_at_it():
    """synthetic_crossing's person, a column of points, in frame 7 at (6, 0.8): the rays 0.1-0.2 m
    beside the column, through its 0.2 m cells, go on to the wall at x = 11; those through it (within
    1.5 cm: 2.6 m away a ray meets a return within 2 cm) stop."""
    poses, clouds = synthetic_crossing()
    static = build_static_map(poses, clouds, UGV, 15.0, MapSettings())
    grid = GridSpec(radius=15.0, num_directions=1440)  # 0.25 degrees: several rays cross the cell
    angles = grid.direction_angles()
    k = 7
    pose = poses[k]
    label = label_frame(static, pose, grid, UGV, Mount(height=0.8), k)
    dx, dy = 6.0 - pose[0, 3], -2.0 + 0.4 * k
    offset = np.abs(np.sin(angles) * dx - np.cos(angles) * dy)  # each ray's distance from the column
    ahead = np.cos(angles) > 0.9
    through = ahead & (offset < 0.015)
    beside = ahead & (offset > 0.1) & (offset < 0.2)
    assert through.any() and beside.any()
    assert np.allclose(label.depths[through], np.hypot(dx, dy), atol=0.1)
    wall = (11.0 - pose[0, 3]) / np.cos(angles[beside])
    assert np.allclose(label.depths[beside], wall, atol=0.3)  # on to the wall
    # A walker moves while the sweep passes it: the rays that clip its cells beside its returns are
    # not trusted; those through it are, and so are those that pass clear of its cells.
    clear = ahead & (offset > 0.5) & (offset < 1.0)
    assert (label.confidence[beside] < TRUSTED).any() and (label.confidence[through] >= TRUSTED).all()
    assert (label.confidence[clear] >= TRUSTED).all()


def test_a_ray_beside_a_column_goes_on_and_one_between_a_walls_sparse_returns_stops():
    """A static column (its near half, radius 0.1 m, at (6, 0)) before a wall at x = 11: rays that
    clip its 0.2 m cells 0.05-0.15 m beside its surface pass it (its returns all lie on one side)
    and end at the wall; rays through it stop at its face. A wall at y = 3 seen as returns 0.18 m
    apart: a ray crossing it between two returns, none within FACE_WIDTH, has returns on both
    sides and stops at the wall."""
    poses = driving_along_x(8, 0.3, 0.8)
    gx, gy = np.meshgrid(np.arange(-4.0, 14.0, 0.1), np.arange(-2.9, 8.0, 0.1))  # on beyond the wall
    ground = np.stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)], 1)
    t, z = np.meshgrid(np.linspace(np.pi / 2, 3 * np.pi / 2, 24), np.arange(0.0, 1.5, 0.05))
    column = np.stack([6.0 + 0.1 * np.cos(t.ravel()), 0.1 * np.sin(t.ravel()), z.ravel()], 1)
    wy, wz = np.meshgrid(np.arange(-3.0, 3.0, 0.05), np.arange(0.0, 2.0, 0.1))
    back = np.stack([np.full(wy.size, 11.0), wy.ravel(), wz.ravel()], 1)
    sx, sz = np.meshgrid(np.arange(-4.0, 14.0, 0.18), np.arange(0.0, 2.0, 0.1))  # one or two per cell
    side = np.stack([sx.ravel(), np.full(sx.size, 3.0), sz.ravel()], 1)
    cloud = np.concatenate([ground, column, back, side])
    static = build_static_map(poses, [cloud] * len(poses), UGV, 15.0, MapSettings())
    grid = GridSpec(radius=15.0, num_directions=1440)
    angles = grid.direction_angles()
    pose = poses[0]
    label = label_frame(static, pose, grid, UGV, Mount(height=0.8))
    dx = 6.0 - pose[0, 3]
    offset = np.abs(np.sin(angles) * dx)  # each ray's distance from the column's axis
    ahead = np.cos(angles) > 0.95
    through = ahead & (offset < 0.05)
    beside = ahead & (offset > 0.15) & (offset < 0.25)
    assert through.any() and beside.any()
    assert np.allclose(label.depths[through], dx - 0.1, atol=0.1)  # its face
    assert np.allclose(label.depths[beside], (11.0 - pose[0, 3]) / np.cos(angles[beside]), atol=0.3)
    crossing = (angles > np.radians(30)) & (angles < np.radians(60))
    ranges = 3.0 / np.sin(angles[crossing])
    hit_x = pose[0, 3] + ranges * np.cos(angles[crossing])
    gap = np.abs((hit_x + 4.0) / 0.18 - np.round((hit_x + 4.0) / 0.18)) * 0.18  # to the nearest return
    between = gap * np.sin(angles[crossing]) > autolabel_module.FACE_WIDTH + 0.005  # no return met
    assert between.any()
    assert (np.abs(label.depths[crossing][between] - ranges[between]) <= 0.5).all()  # stops at the wall


@pytest.mark.parametrize("distance, goes_on", [(3.0, True), (10.0, False)])
def test_a_ray_3_cm_beside_an_upright_goes_on_near_and_stops_far_where_returns_lie_further_apart(distance, goes_on):
    """A rack's upright (8 cm across; its near half as returns 5 mm apart, up to 1.5 m) `distance` m
    ahead of a LiDAR 0.8 m up, a wall 4 m behind it. A ray whose closest return is 2.5-4.5 cm off
    passes beside an upright 3 m away (a return is met within 0.5% of its range, at least 2 cm),
    as cad-sim's truth says. 10 m away the same ray meets it: there a LiDAR's returns lie 3-5 cm
    apart and off across the beam, and a ray that close is within the edge as sampled (the
    hand-labelled OS1-128 street's poles)."""
    poses = driving_along_x(6, 0.05, 0.8)
    wall_x, radius = distance + 4.0, 0.04
    gx, gy = np.meshgrid(np.arange(-2.0, wall_x, 0.1), np.arange(-3.0, 3.0, 0.1))
    ground = np.stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)], 1)
    t, z = np.meshgrid(np.linspace(np.pi / 2, 3 * np.pi / 2, 26), np.arange(0.0, 1.5, 0.05))
    upright = np.stack([distance + radius * np.cos(t.ravel()), radius * np.sin(t.ravel()), z.ravel()], 1)
    wy, wz = np.meshgrid(np.arange(-3.0, 3.0, 0.05), np.arange(0.0, 2.0, 0.1))
    wall = np.stack([np.full(wy.size, wall_x), wy.ravel(), wz.ravel()], 1)
    cloud = np.concatenate([ground, upright, wall])
    # the same returns from every pose, the wall's behind the upright too: beams no LiDAR could cast,
    # so no beam is kept to say where they went (MapSettings.passing_beams; the test below casts them)
    static = build_static_map(poses, [cloud] * len(poses), UGV, 15.0, MapSettings(passing_beams=False))
    grid = GridSpec(radius=15.0, num_directions=2880)
    angles = grid.direction_angles()
    label = label_frame(static, poses[0], grid, UGV, Mount(height=0.8))
    off = np.abs(np.sin(angles)) * distance - radius  # each ray's distance from the upright's edge
    close = (np.cos(angles) > 0.99) & (off > 0.025) & (off < 0.045)
    assert close.any()
    expected = wall_x / np.cos(angles[close]) if goes_on else np.full(close.sum(), distance - radius)
    assert np.allclose(label.depths[close], expected, atol=0.3)


def upright_and_table_scene(passing_beams: bool):
    """A 16-ring LiDAR 0.8 m up driving 1 m along x past a rack's upright (8 cm across, 10 m ahead)
    and a table's top (0.6-0.7 m up, its near edge 6 m ahead at y = -1 to -2), a wall at x = 14:
    the frame-0 label on 5760 directions (1.1 cm apart at the upright)."""
    poses = driving_along_x(10, 0.1, 0.8)
    for k, pose in enumerate(poses):
        pose[1, 3] = 0.004 * k  # the azimuth steps fall elsewhere on the upright each frame
    upright = ((9.96, -0.04, 0.0), (10.04, 0.04, 4.5))
    table = ((6.0, -2.0, 0.6), (7.0, -1.0, 0.7))
    wall = ((14.0, -6.0, 0.0), (14.2, 6.0, 3.0))
    clouds = ringed_scene(poses, lambda k: [upright, table, wall])
    static = build_static_map(poses, clouds, UGV, 15.0, MapSettings(passing_beams=passing_beams))
    grid = GridSpec(radius=15.0, num_directions=5760)
    return grid.direction_angles(), label_frame(static, poses[0], grid, UGV, Mount(height=0.8))


@pytest.mark.parametrize("passing_beams", [True, False])
def test_a_ray_2_to_5_cm_beside_an_upright_goes_on_where_other_beams_went_on_and_a_table_top_stops(passing_beams):
    """cad-sim's truth runs a ray that passes 2-5 cm beside a rack's upright 10 m away on to the wall
    behind; there the LiDAR's returns lie 3.5 cm apart and the ray meets the edge's returns (within
    0.5% of the range). Beams of the other frames that went on through the ray's point, at the
    return's height, say it is free (label/passing_beams.py); without them the ray stops at the
    upright. A ray through the upright, and those to the table's top edge that beams passed
    beneath, stop in both."""
    angles, label = upright_and_table_scene(passing_beams)
    off = np.abs(np.sin(angles)) * 10.0 - 0.04  # each ray's distance from the upright's side at x = 10
    ahead = np.cos(angles) > 0.99
    beside, through = ahead & (off > 0.02) & (off < 0.05), ahead & (off < -0.01)
    assert beside.sum() >= 4 and through.any()
    expected = 14.0 / np.cos(angles[beside]) if passing_beams else np.full(beside.sum(), 9.96)
    assert np.allclose(label.depths[beside], expected, atol=0.3)
    assert np.allclose(label.depths[through], 9.96, atol=0.15)
    bearing = np.arctan2(np.sin(angles), np.cos(angles))
    under_the_table = (bearing < np.arctan2(-1.1, 6.0)) & (bearing > np.arctan2(-1.9, 6.0))
    assert np.allclose(label.depths[under_the_table], 6.0 / np.cos(angles[under_the_table]), atol=0.3)


def test_the_beams_counted_through_a_point_are_those_a_brute_force_count_finds():
    """PassingBeams.counts against a loop over every beam: its angle to the point's bearing within
    `within` / distance, its return more than `beyond` past the point, its height there in the span.
    Points sit on both sides of the -pi / +pi seam."""
    from cad_train.label.passing_beams import PassingBeams

    rng = np.random.default_rng(4)
    origins = [np.array([0.0, 0.0, 0.8]), np.array([1.0, -0.5, 0.7])]
    clouds = [np.column_stack([rng.uniform(-12, 12, (40000, 2)), rng.uniform(-1, 2, 40000)]) for _ in origins]
    clouds[0][:5000, 1] = rng.uniform(-0.05, 0.05, 5000)  # returns behind the sensor along the seam
    clouds[0][:5000, 0] = -np.abs(clouds[0][:5000, 0])
    beams = PassingBeams(origins, clouds)
    x = np.concatenate([rng.uniform(-6, 6, 200), rng.uniform(-6, -1, 50)])
    y = np.concatenate([rng.uniform(-6, 6, 200), rng.uniform(-0.01, 0.01, 50)])
    low, high = rng.uniform(-0.5, 0.5, 250), rng.uniform(0.5, 1.5, 250)
    within, beyond = 0.02, 0.3
    expected = np.zeros(250, int)
    for o, c in zip(origins, clouds, strict=True):
        d = c - o
        reach = np.hypot(d[:, 0], d[:, 1])
        for q in range(250):
            v = np.array([x[q] - o[0], y[q] - o[1]])
            distance = np.hypot(*v)
            if distance < 0.5:  # passing_beams.NEAREST: a sensor's own surroundings are not counted
                continue
            angle = np.abs(np.arctan2(d[:, 1] * v[0] - d[:, 0] * v[1], d[:, 0] * v[0] + d[:, 1] * v[1]))
            z = o[2] + d[:, 2] * distance / reach
            ok = (reach > 0.5) & (angle <= within / distance) & (reach > distance + beyond)
            expected[q] += int((ok & (z > low[q]) & (z < high[q])).sum())
    got = beams.counts(x, y, low, high, within, beyond)
    assert expected[200:].sum() > 0 and expected[:200].sum() > 50  # the seam and the rest are both tested
    np.testing.assert_array_equal(got, expected)


def test_a_walker_keeping_pace_inside_the_blind_ring_is_an_obstacle_of_each_frame():
    """A 16-ring LiDAR 0.8 m up (rings every 2 degrees from -15: the ground shows from 3 m) drives
    0.1 m a frame behind a person who keeps 1.8 m ahead of it for 5 of its 12 frames, then steps
    aside (the corridor VLP-16's frames 0-7). No ground was seen around the person's returns, so
    they had no floor to stand on: neither obstacle nor mover, and the way ahead was free. They
    stand on the ground below the sensor: each of those frames' labels ends at them."""
    poses = driving_along_x(12, 0.1, 0.8)
    beams = sixteen_beams(top=16.0)
    forward = beams[:, 0] > 0.0
    at_walker = 1.8 / np.where(forward, beams[:, 0], 1.0)  # each beam's range to the person's plane
    clouds = []
    for k, pose in enumerate(poses):
        # the person: a 0.4 m wide, 0.3-1.25 m high sheet 1.8 m ahead, where the beams meet it
        walker = pose[:3, 3] + beams * at_walker[:, None]
        met = forward & (np.abs(walker[:, 1]) <= 0.2) & (walker[:, 2] >= 0.3) & (walker[:, 2] <= 1.25) & (k < 5)
        down = (beams[:, 2] < 0) & ~met  # the beams the person stopped leave its shadow
        ground = pose[:3, 3] + beams[down] * (0.8 / -beams[down, 2])[:, None]
        ground = ground[np.hypot(*(ground[:, :2] - pose[:2, 3]).T) < 14.0]
        clouds.append(np.concatenate([ground, walker[met]]))
    robot = UGV.with_sensor_height(0.8)
    static = build_static_map(poses, clouds, robot, 15.0, MapSettings())
    grid = GridSpec(radius=15.0, num_directions=384)
    ahead = int(np.argmin(np.abs(grid.direction_angles())))
    for k in (1, 3, 4):
        label = label_frame(static, poses[k], grid, robot, Mount(height=0.8), k)
        assert label.depths[ahead] == pytest.approx(1.8, abs=0.15), k
    assert (
        label_frame(static, poses[8], grid, robot, Mount(height=0.8), 8).depths[ahead] > 9.0
    )  # gone: to the last ring


@pytest.mark.parametrize("lasting_share", [0.5, 0.0])
def test_a_person_who_stood_a_while_before_a_wall_leaves_the_map_and_a_bin_stays(lasting_share):
    """A robot drives 0.4 m a frame past a wall 4.3 m to its left; a person stands 0.1 m before the
    wall in the first 3 of 16 frames, then leaves. The rays that pass where they stood end on the
    wall or the ground within 0.4 m, too near to carve all of them, but their cells' ground is seen in more frames:
    an obstacle must show in half the frames that see its cell (`MapSettings.lasting_share`). The
    wall and a bin that stands still stay; with the test off (0) the person stays too."""
    poses = driving_along_x(16, 0.4, 0.5)
    wall, bin_box = ((-5.0, 4.3, 0.0), (15.0, 4.5, 2.0)), ((6.0, -2.3, 0.0), (6.4, -1.7, 1.0))
    person = ((3.0, 3.9, 0.0), (3.4, 4.2, 1.8))

    def boxes(k):
        return [wall, bin_box] + ([person] if k < 3 else [])

    settings = MapSettings(lasting_share=lasting_share, porous=PorousSettings(top=0.0))
    static = build_static_map(poses, ringed_scene(poses, boxes), UGV, 15.0, settings)
    stood = static.value_at(static.obstacle, np.array([3.1, 3.3, 3.1, 3.3]), np.array([3.95, 3.95, 4.15, 4.15]), False)
    assert (not stood.any()) if lasting_share else stood.any()
    assert static.value_at(static.obstacle, np.array([6.2]), np.array([-2.0]), False).all()
    assert static.value_at(static.obstacle, np.arange(0.0, 6.0, 0.5), np.full(12, 4.35), False).all()


def test_rays_to_a_wall_beyond_the_map_carve_a_person_who_stood_on_their_way():
    """A robot drives 0.2 m a frame; a person stands 10 m ahead in the first 3 of 12 frames, then
    leaves, before a wall 24 m ahead: beyond the map, which reaches 17 m past the poses. The rays
    that later pass where they stood end on that wall. They carve the person out of the static map
    though their returns lie outside it (at stop 46 only the map's returns were rays, and the
    person's low voxels stayed). The person is still an obstacle of the frames they stood in, and a
    bin that stands still stays. The lasting test is off: this test is of carving."""
    poses = driving_along_x(12, 0.2, 0.5)
    wall, bin_box = ((24.0, -15.0, 0.0), (24.5, 15.0, 3.0)), ((6.0, -2.3, 0.0), (6.4, -1.7, 1.0))
    person = ((10.0, 1.8, 0.0), (10.4, 2.2, 1.8))

    def boxes(k):
        return [wall, bin_box] + ([person] if k < 3 else [])

    settings = MapSettings(lasting_share=0.0, porous=PorousSettings(top=0.0))
    static = build_static_map(poses, ringed_scene(poses, boxes), UGV, 15.0, settings)
    x, y = np.array([10.1, 10.3, 10.1, 10.3]), np.array([1.9, 1.9, 2.1, 2.1])
    assert not static.value_at(static.obstacle, x, y, False).any()
    assert static.value_at(static.moving_cells(0), x, y, False).any()
    assert static.value_at(static.obstacle, np.array([6.2]), np.array([-2.0]), False).all()
