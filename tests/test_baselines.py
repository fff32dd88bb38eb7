"""The geometric baselines on hand-made clouds whose answers are known."""

import numpy as np
import pytest

from cad_layer.ground import ground_transform
from cad_train.evaluation.baselines import HeightBand, PolarGroundFit, baseline_from_dict
from cad_train.profiles import UGV

N, R = 8, 10.0  # direction 4 looks along +x, direction 6 along +y
MOUNT = ground_transform(UGV.sensor_height)  # the LiDAR 0.8 m above the ground, level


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
    depths = HeightBand(min_height=0.3).predict([frame], [pose()], UGV, R, N, MOUNT)
    expected = np.full(N, R)
    expected[4], expected[6] = 5.0, 7.0
    np.testing.assert_allclose(depths, expected)


def test_merged_height_band_moves_history_into_the_current_frame():
    current = cloud((5, 0, 0))
    history = cloud((2, 0, 0))  # seen from 1 m further along x: 3 m ahead of the current sensor
    band = HeightBand(min_height=0.3, merged_frames=1)
    assert band.predict([current, history], [pose(0.0), pose(1.0)], UGV, R, N, MOUNT)[4] == pytest.approx(3.0)
    assert HeightBand(min_height=0.3).predict([current, history], [pose(0.0), pose(1.0)], UGV, R, N, MOUNT)[4] == 5.0


def test_height_band_works_above_the_ground_of_a_tilted_mount():
    mount = ground_transform(1.7, pitch_deg=5.0)
    ground = np.array([[x, y, 0.0, 1.0] for x in np.arange(-9, 9.5, 0.5) for y in (-3, 0, 3)])
    post = np.array([[6.0, 0.0, h, 1.0] for h in (0.5, 1.0)])  # 0.5-1.0 m above the road, 6 m ahead
    in_sensor = (np.linalg.inv(mount) @ np.vstack([ground, post]).T).T[:, :3]
    depths = HeightBand(min_height=0.3).predict([cloud(*in_sensor)], [pose()], UGV, R, N, mount)
    expected = np.full(N, R)
    expected[4] = 6.0  # the pitched ground 9 m ahead would sit 0.8 m "high" without the levelling
    np.testing.assert_allclose(depths, expected, atol=1e-6)


def test_height_band_ignores_nan_points():
    frame = cloud((np.nan, 0, 0), (5, 0, 0))
    assert HeightBand().predict([frame], [pose()], UGV, R, N, MOUNT)[4] == pytest.approx(5.0)


def ray(angle, r0, r1, height_of_range, step=0.05):
    r = np.arange(r0, r1, step)
    return np.column_stack([r * np.cos(angle), r * np.sin(angle), height_of_range(r) - UGV.sensor_height])


def test_ground_fit_finds_a_drop_an_obstacle_and_leaves_a_gentle_slope_free():
    drop = ray(0.0, 0.5, 9.5, lambda r: np.where(r < 6.0, 0.0, -0.3))  # a 0.3 m drop at 6 m along +x
    wall = np.vstack([ray(np.pi / 2, 0.5, 4.0, lambda r: 0 * r), ray(np.pi / 2, 4.0, 4.01, lambda r: 0.5 + 0 * r)])
    slope = ray(-np.pi / 2, 0.5, 9.5, lambda r: 0.01 * r)  # 1% rise: drivable
    frame = cloud(*np.vstack([drop, wall, slope]))
    fit = PolarGroundFit(obstacle_height=0.1, drop_height=0.15, max_slope=0.02)
    depths = fit.predict([frame], [pose()], UGV, R, N, MOUNT)
    assert abs(depths[4] - 6.0) <= fit.bin_size + 0.05
    assert depths[6] == pytest.approx(4.0, abs=0.01)
    assert depths[2] == R  # the slope along -y
    assert depths[0] == R  # no points at all


def test_ground_fit_lets_overhangs_above_the_vehicle_pass():
    ground = ray(0.0, 0.5, 9.5, lambda r: 0 * r)
    canopy = ray(0.0, 3.0, 5.0, lambda r: 0 * r + 1.5)  # above the 1.0 m vehicle
    depths = PolarGroundFit().predict([cloud(*np.vstack([ground, canopy]))], [pose()], UGV, R, N, MOUNT)
    assert depths[4] == R


def test_baseline_from_dict_refuses_unknown_kinds_and_fields():
    assert isinstance(baseline_from_dict({"kind": "ground-fit"}), PolarGroundFit)
    with pytest.raises(ValueError, match="unknown baseline"):
        baseline_from_dict({"kind": "voxel-layer"})
    with pytest.raises(ValueError):
        baseline_from_dict({"kind": "height-band", "min_hieght": 0.2})
