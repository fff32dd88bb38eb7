"""LiDAR beam models: beam elevations, azimuth steps, range limits, noise and dropout."""

from __future__ import annotations

import numpy as np
from pydantic import BaseModel, ConfigDict, Field


class SensorModel(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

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

    def directions(self, azimuth_offset: float = 0.0, elevation_offsets_deg: np.ndarray | None = None) -> np.ndarray:
        """Unit beam directions in the sensor frame, beam-major: (beams * azimuth_steps, 3)."""
        elevation = np.asarray(self.elevations_deg, np.float64)
        if elevation_offsets_deg is not None:
            elevation = elevation + elevation_offsets_deg
        elevation = np.deg2rad(elevation)[:, None]
        azimuth = azimuth_offset + np.linspace(-np.pi, np.pi, self.azimuth_steps, endpoint=False)[None, :]
        cos_e = np.cos(elevation)
        return np.stack(
            np.broadcast_arrays(cos_e * np.cos(azimuth), cos_e * np.sin(azimuth), np.sin(elevation)), axis=-1
        ).reshape(-1, 3)

    @property
    def num_beams(self) -> int:
        return len(self.elevations_deg)


def _hdl64_elevations() -> tuple[float, ...]:
    # Two blocks of 32 lasers: +2.0 .. -8.33 deg (about 1/3 deg apart) and -8.83 .. -24.33 (1/2 deg).
    return tuple(np.concatenate([np.linspace(2.0, -8.33, 32), np.linspace(-8.83, -24.33, 32)]).round(3))


SENSORS = {
    "vlp16": SensorModel(
        name="vlp16",
        elevations_deg=tuple(float(e) for e in np.arange(-15, 16, 2)),
        azimuth_steps=1800,
        min_range=0.5,
        max_range=100.0,
        range_noise=0.02,
    ),
    "hdl64": SensorModel(
        name="hdl64",
        elevations_deg=_hdl64_elevations(),
        azimuth_steps=2083,
        min_range=1.2,
        max_range=120.0,
        range_noise=0.015,
    ),
    "os1-64": SensorModel(
        name="os1-64",
        elevations_deg=tuple(np.linspace(-22.5, 22.5, 64).round(3)),
        azimuth_steps=1024,
        min_range=0.5,
        max_range=120.0,
        range_noise=0.02,
    ),
    "os1-128": SensorModel(
        name="os1-128",
        elevations_deg=tuple(np.linspace(-22.5, 22.5, 128).round(3)),
        azimuth_steps=1024,
        min_range=0.5,
        max_range=120.0,
        range_noise=0.02,
    ),
}


def sensor_model(name_or_model: str | SensorModel) -> SensorModel:
    if isinstance(name_or_model, SensorModel):
        return name_or_model
    try:
        return SENSORS[name_or_model]
    except KeyError:
        raise ValueError(f"unknown sensor {name_or_model!r}; known: {', '.join(SENSORS)}") from None
