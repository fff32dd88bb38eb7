"""The ground-referenced model frame: heights, tilts, mounts from tf, and bad values."""

import math

import numpy as np
import pytest

from cad_layer.ground import ground_from_mount, ground_transform


def rotation(roll, pitch, yaw):
    r, p, y = np.radians([roll, pitch, yaw])
    rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    return rz @ ry @ rx


def test_a_tilted_sensor_sees_the_ground_level_after_the_transform():
    # A LiDAR 1.2 m up, pitched 5 degrees nose down: ground points in its own frame.
    sensor = np.eye(4)
    sensor[:3, :3], sensor[2, 3] = rotation(2.0, 5.0, 0.0), 1.2
    ground_points = np.array([[x, y, 0.0, 1.0] for x in (-8, -2, 3, 10) for y in (-5, 0, 6)])
    in_sensor = (np.linalg.inv(sensor) @ ground_points.T).T
    moved = (ground_transform(1.2, roll_deg=2.0, pitch_deg=5.0) @ in_sensor.T).T
    np.testing.assert_allclose(moved[:, 2], 0.0, atol=1e-9)
    np.testing.assert_allclose(np.hypot(moved[:, 0], moved[:, 1]), np.hypot(ground_points[:, 0], ground_points[:, 1]))


def test_mount_from_tf_keeps_height_and_tilt_and_drops_yaw_and_offset():
    mount = np.eye(4)
    mount[:3, :3] = rotation(-3.0, 4.0, 90.0)
    mount[:3, 3] = [0.4, -0.1, 0.85]
    expected = ground_transform(0.85, roll_deg=-3.0, pitch_deg=4.0)
    np.testing.assert_allclose(ground_from_mount(mount), expected, atol=1e-9)


@pytest.mark.parametrize("height", [0.0, -1.0, float("nan"), 7.0])
def test_impossible_heights_are_refused(height):
    with pytest.raises(ValueError, match="height above the ground"):
        ground_transform(height)


def test_impossible_tilt_is_refused():
    with pytest.raises(ValueError, match="pitch must be within"):
        ground_transform(1.0, pitch_deg=45.0)
    mount = np.eye(4)
    mount[2, 3] = -0.5  # a footprint above the sensor: the frames are swapped
    with pytest.raises(ValueError, match="tf z"):
        ground_from_mount(mount)
