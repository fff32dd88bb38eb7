"""LiDAR beam models: beam elevations, azimuth steps, range limits, noise and dropout."""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from cad_train.common.strict import Strict


class SensorModel(Strict):
    name: str
    elevations_deg: tuple[float, ...] = Field(min_length=1)
    azimuth_steps: int = Field(ge=16, le=8192)
    rate_hz: float = Field(10.0, gt=0.0, le=50.0)
    min_range: float = Field(0.9, ge=0.0)
    max_range: float = Field(100.0, gt=1.0, le=300.0)
    range_noise: float = Field(0.015, ge=0.0, le=0.5, description="m, std of Gaussian range noise")
    dropout: float = Field(0.02, ge=0.0, lt=1.0, description="share of returns lost at any range")
    far_dropout: float = Field(0.15, ge=0.0, lt=1.0, description="extra loss at max range, growing with range^2")
    beam_jitter_deg: float = Field(0.1, ge=0.0, le=2.0, description="std of each laser's fixed elevation error")
    angle_noise_deg: float = Field(0.02, ge=0.0, le=1.0, description="std of per-return angular noise")
    pattern: Literal["spinning", "non-repetitive"] = "spinning"

    def directions(
        self,
        azimuth_offset: float = 0.0,
        elevation_offsets_deg: np.ndarray | None = None,
        rng: np.random.Generator | None = None,
    ) -> np.ndarray:
        """Unit beam directions in the sensor frame, beam-major: (beams * azimuth_steps, 3). A
        non-repetitive sensor draws every sweep's elevations from `rng` within its field of view."""
        elevation = np.asarray(self.elevations_deg, np.float64)
        if elevation_offsets_deg is not None:
            elevation = elevation + elevation_offsets_deg
        elevation = np.deg2rad(elevation)[:, None]
        azimuth = azimuth_offset + np.linspace(-np.pi, np.pi, self.azimuth_steps, endpoint=False)[None, :]
        if self.pattern == "non-repetitive":
            rng = rng or np.random.default_rng(0)
            low, high = elevation.min(), elevation.max()
            elevation = rng.uniform(low, high, (self.num_beams, self.azimuth_steps))
            azimuth = azimuth + rng.uniform(0, 2 * np.pi / self.azimuth_steps, elevation.shape)
        cos_e = np.cos(elevation)
        return np.stack(
            np.broadcast_arrays(cos_e * np.cos(azimuth), cos_e * np.sin(azimuth), np.sin(elevation)), axis=-1
        ).reshape(-1, 3)

    @property
    def num_beams(self) -> int:
        return len(self.elevations_deg)


# The 64 lasers of KITTI's HDL-64E, measured off the real SemanticKITTI scan (median elevation of each
# ring seen from the sensor origin; the rings are the scan's azimuth wraps): not the datasheet's even
# blocks. Top to bottom, degrees.
KITTI_HDL64_DEG = (
    2.39, 2.23, 1.89, 1.6, 1.18, 0.88, 0.52, 0.23, -0.12, -0.47, -0.86, -1.16,
    -1.48, -1.87, -2.2, -2.51, -2.85, -3.16, -3.5, -3.8, -4.19, -4.5, -4.84, -5.18,
    -5.48, -5.82, -6.13, -6.41, -6.68, -7.06, -7.4, -7.62, -7.96, -8.39, -8.89, -9.35,
    -9.96, -10.79, -10.8, -11.31, -11.75, -12.21, -12.65, -13.2, -13.75, -14.62, -15.12, -15.47,
    -16.03, -16.53, -17.04, -17.54, -18.05, -18.52, -18.91, -19.46, -19.91, -20.42, -21.0, -21.44,
    -21.86, -22.36, -23.02, -23.58,
)  # fmt: skip
# VLP-32C factory elevations (datasheet), bottom to top.
VLP32C_DEG = (
    -25.0, -15.639, -11.31, -8.843, -7.254, -6.148, -5.333, -4.667, -4.0, -3.667, -3.333, -3.0, -2.667, -2.333,
    -2.0, -1.667, -1.333, -1.0, -0.667, -0.333, 0.0, 0.333, 0.667, 1.0, 1.333, 1.667, 2.333, 3.333, 4.667, 7.0,
    10.333, 15.0,
)  # fmt: skip


def _dense_middle(low: float, high: float, dense: tuple[float, float], beams: int, share: float) -> tuple[float, ...]:
    """Beams packed near the horizon (VLS-128, Pandar64): `share` of them within `dense`."""
    n_dense = int(round(beams * share))
    n_low = int(round((beams - n_dense) * (dense[0] - low) / ((dense[0] - low) + (high - dense[1]))))
    parts = [
        np.linspace(low, dense[0], n_low, endpoint=False),
        np.linspace(dense[0], dense[1], n_dense, endpoint=False),
        np.linspace(dense[1], high, beams - n_dense - n_low),
    ]
    return tuple(float(e) for e in np.concatenate(parts).round(3))


def _uniform(low: float, high: float, beams: int) -> tuple[float, ...]:
    return tuple(float(e) for e in np.linspace(low, high, beams).round(3))


def _ouster(name: str, fov: float, beams: int, max_range: float) -> SensorModel:
    return SensorModel(
        name=name, elevations_deg=_uniform(-fov / 2, fov / 2, beams), azimuth_steps=1024, min_range=0.3,
        max_range=max_range, range_noise=0.02,
    )  # fmt: skip


def _sensors() -> dict[str, SensorModel]:
    spinning = [
        SensorModel(name="vlp16", elevations_deg=_uniform(-15, 15, 16), azimuth_steps=1800, min_range=0.5,
                    max_range=100.0, range_noise=0.02),
        SensorModel(name="vlp32c", elevations_deg=VLP32C_DEG, azimuth_steps=1800, min_range=0.5, max_range=200.0),
        SensorModel(name="hdl32e", elevations_deg=_uniform(-30.67, 10.67, 32), azimuth_steps=2170, min_range=0.5,
                    max_range=100.0, range_noise=0.02),
        SensorModel(name="hdl64", elevations_deg=KITTI_HDL64_DEG, azimuth_steps=2083, min_range=1.2,
                    max_range=120.0),
        SensorModel(name="vls128", elevations_deg=_dense_middle(-25, 15, (-5, 3), 128, 0.6), azimuth_steps=1800,
                    min_range=0.5, max_range=245.0, range_noise=0.02),
        SensorModel(name="pandar64", elevations_deg=_dense_middle(-25, 15, (-6, 2), 64, 0.75), azimuth_steps=1800,
                    min_range=0.3, max_range=200.0, range_noise=0.02),
        SensorModel(name="pandar-xt32", elevations_deg=_uniform(-16, 15, 32), azimuth_steps=2000, min_range=0.05,
                    max_range=120.0, range_noise=0.01),
        # Hesai QT64, a dome for robots: 104.2 deg of elevation (datasheet; spaced evenly here), 0.6 deg
        # azimuth at 10 Hz, 0.1-60 m. In no training set: the unseen sensor of docs/training.md's adaptation.
        SensorModel(name="hesai-qt64", elevations_deg=_uniform(-52.1, 52.1, 64), azimuth_steps=600, min_range=0.1,
                    max_range=60.0, range_noise=0.03),
    ]  # fmt: skip
    ouster = [
        _ouster(f"{kind}-{beams}", fov, beams, max_range)
        for kind, fov, max_range in (("os0", 90.0, 50.0), ("os1", 45.0, 120.0), ("os2", 22.5, 240.0))
        for beams in (32, 64, 128)
    ]
    # OS1-32 with the gradient beam spacing (the real OS-1-32-G scan spans -15.1 .. +13.2 degrees).
    ouster.append(
        SensorModel(name="os1-32-gradient", elevations_deg=_dense_middle(-15.1, 13.2, (-4, 4), 32, 0.5),
                    azimuth_steps=1024, min_range=0.3, max_range=120.0, range_noise=0.02)
    )  # fmt: skip
    # Livox Mid-360: non-repetitive; each sweep a fresh random pattern over -7..+52 deg (see directions).
    livox = SensorModel(
        name="livox-mid360", elevations_deg=_uniform(-7, 52, 40), azimuth_steps=500, min_range=0.1,
        max_range=70.0, range_noise=0.02, pattern="non-repetitive",
    )  # fmt: skip
    return {s.name: s for s in [*spinning, *ouster, livox]}


SENSORS = _sensors()
# In no training set (benchmark v1, v2, cad-nav's random sensors): the unseen sensor of the
# semi-supervised adaptation study (docs/training.md).
HELD_OUT_SENSORS = ("hesai-qt64",)
# The mounts users have (design.md): robots carry their LiDAR low, cars on the roof.
CAR_SENSORS = ("hdl64", "vls128", "pandar64", "os2-64", "os2-128", "vlp32c", "hdl32e", "os1-64", "os1-128",
               "os1-32-gradient")  # fmt: skip


def sensor_model(name_or_model: str | SensorModel) -> SensorModel:
    if isinstance(name_or_model, SensorModel):
        return name_or_model
    try:
        return SENSORS[name_or_model]
    except KeyError:
        raise ValueError(f"unknown sensor {name_or_model!r}; known: {', '.join(SENSORS)}") from None
