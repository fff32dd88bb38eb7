"""The frame the model works in: the ground below the LiDAR, levelled (design.md).

Origin on the ground straight below the sensor, z up, x along the sensor's forward direction with
roll and pitch removed. CAD depths stay horizontal distances from the LiDAR's vertical axis, so
only heights (and the tilt) change: a model then sees the same road at every mount height.
`model_frame` below is the rigid 4x4 that maps current-sensor coordinates into that frame.
"""

from __future__ import annotations

import math

import numpy as np

INPUT_FRAME = "ground"  # recorded in every exported model (metadata `input_frame`)
MAX_SENSOR_HEIGHT = 5.0  # m; above this a height is a unit or frame mistake, not a mount
MAX_TILT_DEG = 30.0


def check_sensor_height(height: float, source: str = "sensor height") -> float:
    value = float(height)
    if not math.isfinite(value) or not 0.0 < value <= MAX_SENSOR_HEIGHT:
        raise ValueError(
            f"{source} must be the LiDAR's height above the ground in metres, within (0, {MAX_SENSOR_HEIGHT}], "
            f"got {height!r}"
        )
    return value


def ground_transform(sensor_height: float, roll_deg: float = 0.0, pitch_deg: float = 0.0) -> np.ndarray:
    """Sensor -> ground frame for a LiDAR `sensor_height` m above the ground, rolled and pitched by
    the given angles (the sensor's attitude: R = Ry(pitch) Rx(roll), as tf and REP 103 give it)."""
    height = check_sensor_height(sensor_height)
    for name, angle in (("roll", roll_deg), ("pitch", pitch_deg)):
        if not math.isfinite(angle) or abs(angle) > MAX_TILT_DEG:
            raise ValueError(f"sensor {name} must be within +-{MAX_TILT_DEG} degrees, got {angle!r}")
    r, p = math.radians(roll_deg), math.radians(pitch_deg)
    cr, sr, cp, sp = math.cos(r), math.sin(r), math.cos(p), math.sin(p)
    m = np.eye(4)
    m[:3, :3] = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]]) @ np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    m[2, 3] = height
    return m


def mount_of(base_to_sensor: np.ndarray) -> dict[str, float]:
    """sensor_height, roll_deg, pitch_deg of the sensor's pose in a footprint frame on the ground
    (tf base_footprint <- sensor); its yaw and horizontal offset do not matter (the model frame stays
    centred on the LiDAR's axis)."""
    mount = np.asarray(base_to_sensor, np.float64)
    if mount.shape != (4, 4) or not np.isfinite(mount).all():
        raise ValueError(f"the mount must be a finite 4x4 transform, got shape {mount.shape}")
    rotation = mount[:3, :3]
    yaw = math.atan2(rotation[1, 0], rotation[0, 0])
    c, s = math.cos(yaw), math.sin(yaw)
    tilt = np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]]) @ rotation  # Rz(-yaw) R = Ry(pitch) Rx(roll)
    return {
        "sensor_height": check_sensor_height(mount[2, 3], "the mount's height (tf z)"),
        "roll_deg": math.degrees(math.atan2(tilt[2, 1], tilt[2, 2])),
        "pitch_deg": math.degrees(math.asin(max(-1.0, min(1.0, -tilt[2, 0])))),
    }


def ground_from_mount(base_to_sensor: np.ndarray) -> np.ndarray:
    """Sensor -> ground frame from tf base_footprint <- sensor (see mount_of)."""
    return ground_transform(**mount_of(base_to_sensor))


def crop_ego_body(points: np.ndarray, box: tuple[float, float, float, float] | None) -> np.ndarray:
    """The points outside the robot's own body: `box` = (front, back, left, right) in metres around
    the LiDAR's axis in its own frame (x forward, y left), every height below the sensor. Drivers
    that do not crop the vehicle send these returns; in one frame nothing tells them from an obstacle
    that close, so the runtime crops them when the robot's size is given."""
    if box is None:
        return points
    values = np.asarray(box, np.float64)
    if values.shape != (4,) or not np.isfinite(values).all() or (values < 0).any():
        raise ValueError(f"ego box (front, back, left, right) must be 4 finite metres >= 0, got {box}")
    front, back, left, right = values
    x, y, z = points[:, 0], points[:, 1], points[:, 2]
    inside = (x <= front) & (x >= -back) & (y <= left) & (y >= -right) & (z < 0)
    return points[~inside]
