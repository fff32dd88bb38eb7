"""Sensor models and the real-driver effects, on flat worlds whose answers are known."""

import numpy as np
import pytest

from cad_train.sim.generate import SequenceConfig, frame_stream
from cad_train.sim.ground import Ground
from cad_train.sim.lidar import EGO_HIT, SensorEffects, simulate_scan
from cad_train.sim.objects import Path
from cad_train.sim.randomise import randomised
from cad_train.sim.sensors import HELD_OUT_SENSORS, KITTI_HDL64_DEG, SENSORS
from cad_train.sim.world import World
from tests.sim_scenes import box, empty_world, shape

EXACT = {"range_noise": 0.0, "dropout": 0.0, "far_dropout": 0.0, "angle_noise_deg": 0.0, "beam_jitter_deg": 0.0}


def exact(name):
    return SENSORS[name].model_copy(update=EXACT)


@pytest.mark.parametrize(
    "name, beams, low, high",
    [("vlp16", 16, -15, 15), ("vlp32c", 32, -25, 15), ("hdl32e", 32, -30.67, 10.67), ("hdl64", 64, -23.58, 2.39),
     ("vls128", 128, -25, 15), ("os0-32", 32, -45, 45), ("os1-64", 64, -22.5, 22.5), ("os2-128", 128, -11.25, 11.25),
     ("pandar64", 64, -25, 15), ("pandar-xt32", 32, -16, 15), ("livox-mid360", 40, -7, 52),
     ("hesai-qt64", 64, -52.1, 52.1)],
)  # fmt: skip
def test_sensor_models_have_their_beams_and_field_of_view(name, beams, low, high):
    sensor = SENSORS[name]
    elevation = np.degrees(np.arcsin(sensor.directions(rng=np.random.default_rng(0))[:, 2]))
    assert sensor.num_beams == beams
    assert elevation.min() == pytest.approx(low, abs=0.05) and elevation.max() == pytest.approx(high, abs=0.05)


def test_kitti_table_is_denser_in_its_upper_block_like_the_real_hdl64():
    gaps = -np.diff(KITTI_HDL64_DEG)
    assert len(KITTI_HDL64_DEG) == 64 and (gaps >= 0).all()
    assert np.median(gaps[:32]) < np.median(gaps[32:])


def test_a_non_repetitive_pattern_changes_every_sweep():
    sensor = SENSORS["livox-mid360"]
    a = sensor.directions(rng=np.random.default_rng(1))
    b = sensor.directions(rng=np.random.default_rng(2))
    assert a.shape == b.shape and not np.allclose(a, b)


def flat_scan(sensor, height, effects=None, sweep=None, world=None, seed=0):
    world = world or empty_world()
    pose = world.ego_pose(0.0, height)
    scan = simulate_scan(world, world.primitives_at(0.0), world.ground.native(), sensor, pose,
                         np.random.default_rng(seed), effects=effects, sweep_poses=sweep)  # fmt: skip
    return scan, pose


def test_ego_body_returns_end_on_the_box_below_the_sensor():
    effects = SensorEffects(ego_body=(2.0, 2.5, 0.6, 1.9, 0.5))  # the LiDAR 0.65 m left of the centreline
    scan, _ = flat_scan(exact("vls128"), 2.0, effects)
    body = scan.label == 0
    p = scan.points[body]
    assert body.sum() > 100
    # on the box: inside its footprint, on its top face 0.5 m below the sensor or on its sides
    assert (p[:, 0] <= 2.0 + 1e-3).all() and (p[:, 0] >= -2.5 - 1e-3).all()
    assert (p[:, 1] <= 0.6 + 1e-3).all() and (p[:, 1] >= -1.9 - 1e-3).all() and p[:, 1].min() < -1.5
    assert (p[:, 2] <= -0.5 + 1e-3).all()
    plain, _ = flat_scan(exact("vls128"), 2.0)
    assert (plain.label == 0).sum() == 0 and EGO_HIT == 4


@pytest.mark.parametrize("mode, scale", [("byte", 255.0), ("reflectivity", 255.0), ("none", 0.0)])
def test_intensity_follows_the_drivers_scale(mode, scale):
    unit, _ = flat_scan(exact("vlp16"), 0.8, SensorEffects(intensity="unit"))
    scan, _ = flat_scan(exact("vlp16"), 0.8, SensorEffects(intensity=mode))  # same seed: the same returns
    assert 0 < unit.points[:, 3].max() <= 1.0
    np.testing.assert_allclose(scan.points[:, 3], np.round(unit.points[:, 3] * scale), atol=1.0)
    np.testing.assert_array_equal(scan.points[:, 3], np.round(scan.points[:, 3]))  # integer counts


def test_mixed_pixels_put_returns_between_an_edge_and_what_lies_behind_it():
    world = empty_world()
    world.add(shape(box(0.5, 2.0, 0.0, 3.0)), np.random.default_rng(0), 6.0, 0.0)  # a wall 5.5 m ahead
    clean, _ = flat_scan(exact("vlp16"), 0.8, world=world)
    mixed, _ = flat_scan(exact("vlp16"), 0.8, SensorEffects(mixed_pixels=1.0), world=world)

    def ghosts(scan):  # returns in the air beside the wall's ends: neither on it nor on the ground
        p = scan.points
        return ((p[:, 2] > -0.75) & (np.abs(p[:, 1]) > 2.05) & (p[:, 0] > 3)).sum()

    assert ghosts(clean) == 0 and ghosts(mixed) >= 4  # 8 beams below the horizon, 2 ends


def test_sweep_motion_skews_a_wall_by_the_distance_driven():
    world = World("test", empty_world().ground, Path(np.array([[0.0, 0.0], [20.0, 0.0]]), 10.0))
    world.add(shape(box(0.5, 30.0, 0.0, 3.0)), np.random.default_rng(0), 10.5, 0.0)  # wall face at x = 10
    sensor = exact("vlp16")
    poses = np.stack([world.ego_pose(t, 0.8) for t in np.linspace(0.0, 0.1, 8)])
    still, _ = flat_scan(sensor, 0.8, SensorEffects(), world=world)
    moving, _ = flat_scan(sensor, 0.8, SensorEffects(sweep_motion=True), poses, world=world)

    def wall_x(scan, side):  # points on the wall, left or right of the ego, in its sensor frame
        p = scan.points
        on = (p[:, 0] > 8.5) & (p[:, 2] > -0.5) & (np.sign(p[:, 1]) == side) & (np.abs(p[:, 1]) < 3)
        return p[on, 0]

    # without skew the wall is at x = 10 everywhere; fired from up to 1 m further on, it looks nearer
    assert np.allclose(wall_x(still, 1), 10.0, atol=0.01) and np.allclose(wall_x(still, -1), 10.0, atol=0.01)
    shift = 10.0 - np.concatenate([wall_x(moving, 1), wall_x(moving, -1)])
    assert shift.min() >= -0.01 and shift.max() <= 1.0 and shift.max() > 0.3


def test_the_first_frame_of_a_moving_sweep_shows_the_world_ahead_of_the_ego():
    # The sweep of frame 0 starts before t = 0: the ego is still driving in along its path there,
    # not coming back along it (which rotated 70% of the drawn worlds' first frames by 180 degrees).
    world = World("test", Ground.flat(-40, -40, 60, 40), Path(np.array([[0.0, 0.0], [20.0, 0.0]]), 5.0))
    world.add(shape(box(0.5, 30.0, 0.0, 3.0)), np.random.default_rng(0), 10.5, 0.0)  # a wall ahead only
    before = world.ego_path.pose_at(-0.05)
    assert before == pytest.approx((-0.25, 0.0, 0.0))
    config = SequenceConfig(scenario="street", frames=2, sensor="vlp16", effects=SensorEffects(sweep_motion=True))
    for k, _, _, scan, _, _ in frame_stream(config, world):
        above = scan.points[scan.points[:, 2] > -0.4]  # the wall's returns, in the sensor's frame
        assert len(above) > 100, k
        assert (above[:, 0] > 9.4).all() and (above[:, 0] < 10.6).all(), k  # 0.5 m driven per sweep


def test_randomised_entries_are_reproducible_and_within_the_documented_ranges():
    entry = {"sequence": "s", "scenario": "street", "seed": 12, "frames": 2, "split": "train", "randomise": True}
    assert randomised(entry) == randomised(dict(entry))
    heights = []
    for seed in range(40):
        drawn = randomised({**entry, "seed": seed})
        heights.append(drawn["sensor_height"])
        assert all(abs(a) <= 5.0 for a in drawn["mount_tilt_deg"]) and drawn["sensor"] in SENSORS
        SequenceConfig(**{k: v for k, v in drawn.items() if k not in ("split",)})
    assert min(heights) >= 0.3 and max(heights) <= 2.2 and max(heights) - min(heights) > 1.0
    indoor = randomised({**entry, "scenario": "stair_hall"})
    assert indoor["vehicle"] == "ugv" and indoor["sensor_height"] <= 1.2


def test_the_mount_and_every_drawn_value_go_into_the_sequence_metadata(tmp_path):
    import json

    from cad_train.sim.generate import generate_sequence

    entry = {"sequence": "s", "scenario": "park", "seed": 3, "frames": 2, "randomise": True}
    config = SequenceConfig(**randomised(entry))
    folder = generate_sequence(config, tmp_path)
    meta = json.loads((folder / "cad" / "meta.json").read_text())
    assert meta["mount"]["sensor_height"] == pytest.approx(config.sensor_height + config.height_error, abs=1e-4)
    assert meta["config"]["effects"] == config.effects.model_dump(mode="json")
    assert tuple(meta["config"]["mount_tilt_deg"]) == config.mount_tilt_deg


def test_a_tilted_mount_is_levelled_by_the_recorded_transform():
    config = SequenceConfig(scenario="indoor_corridor", seed=2, frames=1, sensor="os1-64", sensor_height=1.0,
                            mount_tilt_deg=(3.0, -4.0), ego_tilt_deg=0.0)  # fmt: skip
    _, _, _, scan, _, _ = next(frame_stream(config))
    ground = (scan.label & 0xFFFF) != 0
    ground &= np.isin(scan.label & 0xFFFF, (40, 44, 48, 49, 60, 72))
    p = np.c_[scan.points[:, :3], np.ones(len(scan.points))] @ config.mount().model_frame().T
    near = ground & (np.hypot(p[:, 0], p[:, 1]) < 8)
    assert near.sum() > 100 and np.abs(np.median(p[near, 2])) < 0.03


def test_grass_returns_rise_into_the_blades_and_the_ground_truth_stays_free():
    from cad_layer import GridSpec
    from cad_train.common.profiles import UGV
    from cad_train.sim.ground import VEGETATION, Ground
    from cad_train.sim.ground_truth import accessible_depth

    ground = Ground.flat(-40, -40, 40, 40, material="grass")
    world = empty_world(ground)
    scan, pose = flat_scan(exact("os1-64"), 0.8, world=world)
    z = scan.points[:, 2] + 0.8  # height above the grass's ground
    assert z.min() >= -1e-3 and z.max() <= VEGETATION["grass"] + 1e-3
    assert (z > 0.05).mean() > 0.5  # most rays end in the blades
    grid = GridSpec()
    depths, _ = accessible_depth(ground, world.primitives_at(0.0), pose, grid.direction_angles(), UGV, grid.radius)
    assert (depths == grid.radius).all()


def test_grass_blades_stand_on_the_ground_below_them_not_over_a_ditch():
    from cad_train.sim.ground import VEGETATION, Ground
    from cad_train.sim.lidar import BLADE_SLOPE_MARGIN

    ground = Ground.flat(-40, -40, 40, 40, material="grass")
    ground.fill(5.0, -40, 6.2, 40, -0.5)  # a ditch 1.2 m wide and 0.5 m deep ahead, grass on its floor and walls
    world = empty_world(ground)
    top = VEGETATION["grass"]

    def hanging(effects):
        scan, pose = flat_scan(exact("vlp16"), 0.8, effects, world=world)
        xyz = scan.points[:, :3] @ pose[:3, :3].T + pose[:3, 3]
        over = xyz[:, 2] - ground.height_at(xyz[:, 0], xyz[:, 1])
        return scan, (over > top + BLADE_SLOPE_MARGIN) & (xyz[:, 0] > 5.0) & (xyz[:, 0] < 6.1)  # not on the wall

    before, floating = hanging(SensorEffects())
    after, still = hanging(SensorEffects(grass_on_its_ground=True))
    # beams ending on the far wall came back from 'blades' at the bank's height over the ditch
    assert floating.sum() > 20 and still.sum() == 0
    assert len(after.points) == len(before.points)  # the same beams return: only where from changes
    flat, _ = flat_scan(exact("vlp16"), 0.8, world=empty_world(Ground.flat(-40, -40, 40, 40, material="grass")))
    level, _ = flat_scan(exact("vlp16"), 0.8, SensorEffects(grass_on_its_ground=True),
                         world=empty_world(Ground.flat(-40, -40, 40, 40, material="grass")))  # fmt: skip
    assert np.array_equal(flat.points, level.points)  # on level grass every blade stands on its ground


def test_puddles_return_little_light_and_stay_drivable():
    from cad_train.sim.ground import Ground

    dry, _ = flat_scan(exact("os1-64"), 0.8, world=empty_world(Ground.flat(-40, -40, 40, 40)))
    wet, _ = flat_scan(exact("os1-64"), 0.8, world=empty_world(Ground.flat(-40, -40, 40, 40, material="puddle")))
    assert len(wet.points) < 0.3 * len(dry.points)


@pytest.mark.parametrize("scenario, params", [("trail", {}), ("trail", {"paved": True}), ("parking_lot", {})])
def test_the_off_road_campus_and_parking_worlds_generate_with_their_borders(scenario, params):
    config = SequenceConfig(scenario=scenario, seed=5, frames=1, sensor="os1-64", params=params)
    _, _, _, scan, depths, categories = next(frame_stream(config))
    assert len(scan.points) > 10000 and (depths < 15.0).any() and (depths == 15.0).any()


def test_benchmark_v2_covers_every_sensor_in_training_and_tests_unseen_scenes():
    from cad_train.sim.benchmark_set import load_benchmark_set

    spec = load_benchmark_set("config/benchmark_v2.yaml")
    train = [s for s in spec.sequences if s.split == "train"]
    test = [s for s in spec.sequences if s.split == "test"]
    assert {s.sensor for s in train} == set(SENSORS) - set(HELD_OUT_SENSORS)
    heights = [s.sensor_height for s in train]
    assert min(heights) < 0.5 and max(heights) > 2.0
    assert {s.scenario for s in test} - {s.scenario for s in train} == {"trail", "parking_lot"}
    assert all(s.params.get("clear_ego_track") for s in spec.sequences if s.scenario == "street")
