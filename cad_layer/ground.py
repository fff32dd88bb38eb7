"""The frame the model works in: the ground below the LiDAR, levelled (design.md).

Origin on the ground straight below the sensor, z up, x along the sensor's forward direction with
roll and pitch removed. CAD depths stay horizontal distances from the LiDAR's vertical axis, so
only heights (and the tilt) change: a model then sees the same road at every mount height.
`Mount.model_frame()` is the rigid 4x4 that maps current-sensor coordinates into that frame.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

INPUT_FRAME = "ground"  # recorded in every exported model (metadata `input_frame`)
MAX_SENSOR_HEIGHT = 5.0  # m; above this a height is a unit or frame mistake, not a mount
MAX_TILT_DEG = 30.0


def _as_float(value: object) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def _check_height(height: float, source: str) -> float:
    value = _as_float(height)
    if not math.isfinite(value) or not 0.0 < value <= MAX_SENSOR_HEIGHT:
        raise ValueError(
            f"{source} must be the LiDAR's height above the ground in metres, within (0, {MAX_SENSOR_HEIGHT}], "
            f"got {height!r}"
        )
    return value


@dataclass(frozen=True)
class Mount:
    """The LiDAR over the ground: `height` (m), `roll_deg` and `pitch_deg` (the sensor's attitude,
    R = Ry(pitch) Rx(roll), as tf and REP 103 give it). Validated once, here; every reader of a mount
    (the node's tf and ~sensor_height, sensor.yaml, cad-sim's meta.json, --sensor-height) makes one.
    `source` names where it came from in the errors it raises."""

    height: float
    roll_deg: float = 0.0
    pitch_deg: float = 0.0
    source: str = field(default="sensor height", compare=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "height", _check_height(self.height, self.source))
        for name in ("roll_deg", "pitch_deg"):
            angle = _as_float(getattr(self, name))
            if not math.isfinite(angle) or abs(angle) > MAX_TILT_DEG:
                raise ValueError(
                    f"{self.source}: {name[:-4]} must be within +-{MAX_TILT_DEG} degrees, got {getattr(self, name)!r}"
                )
            object.__setattr__(self, name, angle)

    @classmethod
    def from_tf(cls, base_to_sensor: np.ndarray, source: str = "the mount (tf base_footprint <- sensor)") -> Mount:
        """From the sensor's pose in a footprint frame on the ground (tf base_footprint <- sensor); its
        yaw and horizontal offset do not matter (the model frame stays centred on the LiDAR's axis)."""
        mount = np.asarray(base_to_sensor, np.float64)
        if mount.shape != (4, 4) or not np.isfinite(mount).all():
            raise ValueError(f"{source} must be a finite 4x4 transform, got shape {mount.shape}")
        rotation = mount[:3, :3]
        yaw = math.atan2(rotation[1, 0], rotation[0, 0])
        c, s = math.cos(yaw), math.sin(yaw)
        tilt = np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]]) @ rotation  # Rz(-yaw) R = Ry(pitch) Rx(roll)
        return cls(
            mount[2, 3],
            math.degrees(math.atan2(tilt[2, 1], tilt[2, 2])),
            math.degrees(math.asin(max(-1.0, min(1.0, -tilt[2, 0])))),
            source=f"{source}: its height (tf z)",
        )

    @classmethod
    def from_mapping(cls, values: Mapping, source: str) -> Mount:
        """From the file form: `sensor_height` (m), optional `roll_deg` and `pitch_deg`."""
        if not isinstance(values, Mapping) or "sensor_height" not in values:
            raise ValueError(f"{source}: needs `sensor_height: <m of the LiDAR above the ground>`")
        unknown = set(values) - {"sensor_height", "roll_deg", "pitch_deg"}
        if unknown:
            raise ValueError(
                f"{source}: unknown mount keys {sorted(unknown)}; known: sensor_height, roll_deg, pitch_deg"
            )
        return cls(values["sensor_height"], values.get("roll_deg", 0.0), values.get("pitch_deg", 0.0), source)

    @classmethod
    def from_yaml(cls, path: Path) -> Mount:
        """A sensor.yaml: `sensor_height: <m>`, optional `roll_deg`, `pitch_deg`."""
        try:
            values = yaml.safe_load(Path(path).read_text()) or {}
        except yaml.YAMLError as error:
            raise ValueError(f"{path}: not YAML ({error.__class__.__name__})") from None
        return cls.from_mapping(values, str(path))

    def __str__(self) -> str:  # for logs and messages; repr stays the dataclass's
        return f"height {self.height:.2f} m, roll {self.roll_deg:+.1f} deg, pitch {self.pitch_deg:+.1f} deg"

    def as_mapping(self) -> dict[str, float]:
        """The file form (sensor.yaml, meta.json): sensor_height, roll_deg, pitch_deg."""
        return {"sensor_height": self.height, "roll_deg": self.roll_deg, "pitch_deg": self.pitch_deg}

    def moved(self, roll_deg: float = 0.0, pitch_deg: float = 0.0, height: float = 0.0, source: str = "") -> Mount:
        """This mount with its roll, pitch and height changed by the given amounts (a mount that is
        off, or one corrected); `source` defaults to this one's."""
        return Mount(self.height + height, self.roll_deg + roll_deg, self.pitch_deg + pitch_deg,
                     source=source or self.source)  # fmt: skip

    def with_height(self, height: float, source: str) -> Mount:
        """The same tilt at another height (an override such as --sensor-height)."""
        return Mount(height, self.roll_deg, self.pitch_deg, source)

    def model_frame(self) -> np.ndarray:
        """The rigid 4x4 sensor -> ground frame (module docstring)."""
        r, p = math.radians(self.roll_deg), math.radians(self.pitch_deg)
        cr, sr, cp, sp = math.cos(r), math.sin(r), math.cos(p), math.sin(p)
        m = np.eye(4)
        m[:3, :3] = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]]) @ np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
        m[2, 3] = self.height
        return m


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
