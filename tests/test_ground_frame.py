"""The ground-referenced model frame: heights, tilts, mounts from tf, and bad values."""

import math

import numpy as np
import pytest

from cad_layer.ground import Mount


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
    moved = (Mount(1.2, roll_deg=2.0, pitch_deg=5.0).model_frame() @ in_sensor.T).T
    np.testing.assert_allclose(moved[:, 2], 0.0, atol=1e-9)
    np.testing.assert_allclose(np.hypot(moved[:, 0], moved[:, 1]), np.hypot(ground_points[:, 0], ground_points[:, 1]))


def test_mount_from_tf_keeps_height_and_tilt_and_drops_yaw_and_offset():
    mount = np.eye(4)
    mount[:3, :3] = rotation(-3.0, 4.0, 90.0)
    mount[:3, 3] = [0.4, -0.1, 0.85]
    expected = Mount(0.85, roll_deg=-3.0, pitch_deg=4.0).model_frame()
    np.testing.assert_allclose(Mount.from_tf(mount).model_frame(), expected, atol=1e-9)


@pytest.mark.parametrize("height", [0.0, -1.0, float("nan"), 7.0])
def test_impossible_heights_are_refused(height):
    with pytest.raises(ValueError, match="height above the ground"):
        Mount(height).model_frame()


def test_impossible_tilt_is_refused():
    with pytest.raises(ValueError, match="pitch must be within"):
        Mount(1.0, pitch_deg=45.0).model_frame()
    mount = np.eye(4)
    mount[2, 3] = -0.5  # a footprint above the sensor: the frames are swapped
    with pytest.raises(ValueError, match="tf z"):
        Mount.from_tf(mount).model_frame()


def test_a_mount_is_one_value_however_it_was_read(tmp_path):
    """sensor.yaml, a meta.json mapping, tf and the constructor give equal mounts; the source is
    only named in errors."""
    (tmp_path / "sensor.yaml").write_text("sensor_height: 1.5\nroll_deg: 2.0\n")
    from_yaml = Mount.from_yaml(tmp_path / "sensor.yaml")
    tf = np.eye(4)
    tf[:3, :3], tf[2, 3] = rotation(2.0, 0.0, 30.0), 1.5
    assert from_yaml == Mount(1.5, 2.0) == Mount.from_mapping(from_yaml.as_mapping(), "meta.json")
    assert Mount.from_tf(tf).height == 1.5 and Mount.from_tf(tf).roll_deg == pytest.approx(2.0)
    assert from_yaml.with_height(0.8, "--sensor-height") == Mount(0.8, 2.0)
    assert from_yaml.as_mapping() == {"sensor_height": 1.5, "roll_deg": 2.0, "pitch_deg": 0.0}


@pytest.mark.parametrize(
    "text, message",
    [
        ("height: 1.7\n", "needs `sensor_height"),
        ("sensor_height: tall\n", "sensor.yaml must be the LiDAR's height"),
        ("sensor_height: 1.7\nyaw_deg: 3\n", "unknown mount keys \\['yaw_deg'\\]"),
        ("sensor_height: [1.7\n", "not YAML"),
        ("- 1.7\n", "needs `sensor_height"),
    ],
)
def test_a_bad_sensor_yaml_is_refused_naming_the_file(tmp_path, text, message):
    (tmp_path / "sensor.yaml").write_text(text)
    with pytest.raises(ValueError, match=message):
        Mount.from_yaml(tmp_path / "sensor.yaml")


def test_the_ego_box_crops_the_robots_own_returns_below_the_sensor_only():
    from cad_layer.ground import crop_ego_body

    points = np.array([
        [2.0, 0.5, -1.0, 0],   # on the hood: cropped
        [-2.5, -1.9, -0.8, 0],  # the right side of an off-centre mount: cropped
        [2.0, 0.5, 0.3, 0],    # above the sensor (a sign overhead): kept
        [3.5, 0.0, -1.0, 0],   # beyond the front: kept
        [0.0, 1.3, -1.0, 0],   # beyond the left side: kept
    ], np.float32)  # fmt: skip
    kept = crop_ego_body(points, (3.0, 3.0, 1.2, 2.0))
    np.testing.assert_array_equal(kept, points[2:])
    assert crop_ego_body(points, None) is points
    with pytest.raises(ValueError, match="ego box"):
        crop_ego_body(points, (1.0, 1.0, -1.0, 1.0))


def test_the_node_parameters_refuse_a_malformed_ego_box():
    from pydantic import ValidationError

    from cad_layer.ros.params import NodeParams

    assert NodeParams(ego_box=[3.0, 3.0, 1.2, 2.0]).ego_box == [3.0, 3.0, 1.2, 2.0]
    with pytest.raises(ValidationError, match="ego_box needs 4"):
        NodeParams(ego_box=[1.0, 2.0])
