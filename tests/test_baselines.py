"""The geometric baselines on hand-made clouds whose answers are known."""

import numpy as np
import pytest

from cad_layer import GridSpec
from cad_layer.ground import Mount
from cad_train.common.profiles import UGV
from cad_train.methods.baselines import HeightBand, PolarGroundFit, baseline_from_dict

N, R = 8, 10.0  # direction 4 looks along +x, direction 6 along +y
GRID = GridSpec(radius=R, num_directions=N)
GRID64 = GridSpec(radius=15.0, num_directions=64)
MOUNT = Mount(UGV.sensor_height).model_frame()  # the LiDAR 0.8 m above the ground, level


def cloud(*xyz):
    pts = np.array(xyz, dtype=np.float32)
    return np.column_stack([pts, np.zeros(len(pts), np.float32)])


def pose(x=0.0):
    m = np.eye(4)
    m[0, 3] = x
    return m


def test_height_band_keeps_points_between_min_height_and_the_vehicle_height_above_the_ground():
    z0 = -UGV.sensor_height  # the ground in the sensor frame
    frame = cloud(
        (2, 0, z0),
        (4, 0, z0),  # ground: below min_height
        (3, 0, z0 + 1.3),  # above the vehicle height: passable overhang
        (5, 0, z0 + 0.3),  # exactly min_height: kept, as pointcloud_to_laserscan keeps it
        (0, 7, z0 + 0.8),  # along +y
        (0, -30, 0),  # beyond R
    )
    depths = HeightBand(min_height=0.3).predict([frame], [pose()], UGV, GRID, MOUNT)
    expected = np.full(N, R)
    expected[4], expected[6] = 5.0, 7.0
    np.testing.assert_allclose(depths, expected)


def test_merged_height_band_moves_history_into_the_current_frame():
    current = cloud((5, 0, 0))
    history = cloud((2, 0, 0))  # seen from 1 m further along x: 3 m ahead of the current sensor
    band = HeightBand(min_height=0.3, merged_frames=1)
    assert band.predict([current, history], [pose(0.0), pose(1.0)], UGV, GRID, MOUNT)[4] == pytest.approx(3.0)
    assert HeightBand(min_height=0.3).predict([current, history], [pose(0.0), pose(1.0)], UGV, GRID, MOUNT)[4] == 5.0


def test_height_band_works_above_the_ground_of_a_tilted_mount():
    mount = Mount(1.7, pitch_deg=5.0).model_frame()
    ground = np.array([[x, y, 0.0, 1.0] for x in np.arange(-9, 9.5, 0.5) for y in (-3, 0, 3)])
    post = np.array([[6.0, 0.0, h, 1.0] for h in (0.5, 1.0)])  # 0.5-1.0 m above the road, 6 m ahead
    in_sensor = (np.linalg.inv(mount) @ np.vstack([ground, post]).T).T[:, :3]
    depths = HeightBand(min_height=0.3).predict([cloud(*in_sensor)], [pose()], UGV, GRID, mount)
    expected = np.full(N, R)
    expected[4] = 6.0  # the pitched ground 9 m ahead would sit 0.8 m "high" without the levelling
    np.testing.assert_allclose(depths, expected, atol=1e-6)


def test_height_band_ignores_nan_points():
    frame = cloud((np.nan, 0, 0), (5, 0, 0))
    assert HeightBand().predict([frame], [pose()], UGV, GRID, MOUNT)[4] == pytest.approx(5.0)


def ray(angle, r0, r1, height_of_range, step=0.05):
    r = np.arange(r0, r1, step)
    return np.column_stack([r * np.cos(angle), r * np.sin(angle), height_of_range(r) - UGV.sensor_height])


def test_ground_fit_finds_a_drop_an_obstacle_and_leaves_a_gentle_slope_free():
    drop = ray(0.0, 0.5, 9.5, lambda r: np.where(r < 6.0, 0.0, -0.3))  # a 0.3 m drop at 6 m along +x
    wall = np.vstack([ray(np.pi / 2, 0.5, 4.0, lambda r: 0 * r), ray(np.pi / 2, 4.0, 4.01, lambda r: 0.5 + 0 * r)])
    slope = ray(-np.pi / 2, 0.5, 9.5, lambda r: 0.01 * r)  # 1% rise: drivable
    frame = cloud(*np.vstack([drop, wall, slope]))
    fit = PolarGroundFit(obstacle_height=0.1, drop_height=0.15, max_slope=0.02)
    depths = fit.predict([frame], [pose()], UGV, GRID, MOUNT)
    assert abs(depths[4] - 6.0) <= fit.bin_size + 0.05
    assert depths[6] == pytest.approx(4.0, abs=0.01)
    assert depths[2] == R  # the slope along -y
    assert depths[0] == R  # no points at all


def test_ground_fit_lets_overhangs_above_the_vehicle_pass():
    ground = ray(0.0, 0.5, 9.5, lambda r: 0 * r)
    canopy = ray(0.0, 3.0, 5.0, lambda r: 0 * r + 1.5)  # above the 1.0 m vehicle
    depths = PolarGroundFit().predict([cloud(*np.vstack([ground, canopy]))], [pose()], UGV, GRID, MOUNT)
    assert depths[4] == R


def test_baseline_from_dict_refuses_unknown_kinds_and_fields():
    assert isinstance(baseline_from_dict({"kind": "ground-fit"}), PolarGroundFit)
    with pytest.raises(ValueError, match="unknown baseline"):
        baseline_from_dict({"kind": "voxel-layer"})
    with pytest.raises(ValueError):
        baseline_from_dict({"kind": "height-band", "min_hieght": 0.2})


def _lidar_scene(ground_z, walls, sensor_height=0.8, beams=32, steps=720):
    """A beam fan (-25..+2 deg) swept round over ground z = ground_z(x, y) (ground frame) and walls
    given as (range, first direction, last direction of N = 64, height): the sensor frame's points."""
    elevation = np.deg2rad(np.linspace(-25.0, 2.0, beams))
    azimuth = np.linspace(-np.pi, np.pi, steps, endpoint=False)
    el, az = (a.reshape(-1) for a in np.meshgrid(elevation, azimuth))
    ray = np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)], axis=1)
    down = ray[:, 2] < 0

    def above_ground(t):  # the ray's height over the ground at distance t: falls monotonically here
        hit = ray * t[:, None]
        return hit[:, 2] + sensor_height - ground_z(hit[:, 0], hit[:, 1])

    low, high = np.zeros(len(ray)), np.full(len(ray), 200.0)
    for _ in range(40):  # bisection to the ground hit
        mid = (low + high) / 2
        over = above_ground(mid) > 0
        low, high = np.where(over, mid, low), np.where(over, high, mid)
    t = np.where(down & (above_ground(high) <= 0), high, np.inf)
    direction = np.floor((az + np.pi) / (2 * np.pi / 64)).astype(int) % 64
    for distance, first, last, top in walls:
        inside = (direction >= first) & (direction <= last)
        horizontal = np.cos(el)
        t_wall = distance / horizontal
        z_wall = ray[:, 2] * t_wall + sensor_height
        meets = (
            inside & (t_wall < t) & (z_wall >= ground_z(distance * np.cos(az), distance * np.sin(az))) & (z_wall <= top)
        )
        t = np.where(meets, t_wall, t)
    points = ray * np.where(np.isfinite(t), t, 0.0)[:, None]
    keep = np.isfinite(t) & (np.hypot(points[:, 0], points[:, 1]) < 30)
    return np.c_[points[keep], np.zeros(keep.sum())].astype(np.float32)


def test_patchwork_finds_a_wall_on_flat_ground_and_nothing_where_the_way_is_clear():
    scan = _lidar_scene(lambda x, y: np.zeros_like(x), [(6.0, 28, 36, 1.5)])
    depths = baseline_from_dict({"kind": "patchwork++"}).predict(
        [scan], [pose()], UGV, GridSpec(radius=15.0, num_directions=64), MOUNT
    )
    np.testing.assert_allclose(depths[29:36], 6.0, atol=0.15)
    clear = np.r_[0:24, 41:64]
    assert (depths[clear] == 15.0).all()


def test_patchwork_follows_a_slope_a_height_band_calls_an_obstacle():
    rising = lambda x, y: np.clip(0.12 * (x - 3.0), 0.0, None)  # noqa: E731 (a 12% ramp from 3 m ahead)
    scan = _lidar_scene(rising, [])
    patchwork = baseline_from_dict({"kind": "patchwork++"}).predict(
        [scan], [pose()], UGV, GridSpec(radius=15.0, num_directions=64), MOUNT
    )
    band = HeightBand(min_height=0.3).predict([scan], [pose()], UGV, GRID64, MOUNT)
    ahead = np.arange(28, 36)  # centred on +x
    assert (band[ahead] < 10.0).all()  # the ramp rises above 0.3 m from 5.5 m on
    assert (patchwork[ahead] == 15.0).mean() >= 0.75
