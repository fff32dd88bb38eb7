"""The polar grid: directions, radial bins and the cylinder the pillarizer keeps (design.md)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cad_layer import _native


def ray_angles(num_directions: int) -> np.ndarray:
    """Centre angle (rad) of each of `num_directions` rays, -pi + (j + 0.5) 2pi / N (design.md)."""
    return -np.pi + (np.arange(num_directions) + 0.5) * (2 * np.pi / num_directions)


@dataclass(frozen=True)
class GridSpec:
    """Polar grid around the sensor axis; defaults are the paper's size.

    Direction ``j`` is centred at ``-pi + (j + 0.5) * 2pi / num_directions`` (x forward, y left);
    radial bin ``i`` covers ``[i * dr, (i + 1) * dr)`` with ``dr = radius / num_radial``. Heights
    ``[z_min, z_max)`` are in the current sensor frame.
    """

    radius: float = 15.0
    num_radial: int = 128
    num_directions: int = 384
    z_min: float = -3.0
    z_max: float = 3.0
    min_radius: float = 0.0

    def __post_init__(self) -> None:
        for name in ("num_radial", "num_directions"):
            if not isinstance(getattr(self, name), int | np.integer):
                raise ValueError(f"GridSpec: {name} must be an integer, got {getattr(self, name)!r}")
        # One implementation of the rules: the native core's, which validates the grid it is given.
        object.__setattr__(self, "_native", _native._Grid(**self.as_dict()))

    @property
    def native(self) -> _native._Grid:
        """The grid as the native core's one bound object (what crosses into C++)."""
        return self._native

    def as_dict(self) -> dict[str, float | int]:
        """The six numbers, as exported model metadata records them."""
        return {
            "radius": float(self.radius),
            "num_radial": int(self.num_radial),
            "num_directions": int(self.num_directions),
            "z_min": float(self.z_min),
            "z_max": float(self.z_max),
            "min_radius": float(self.min_radius),
        }

    @property
    def radial_step(self) -> float:
        return self.radius / self.num_radial

    @property
    def direction_step(self) -> float:
        return 2.0 * math.pi / self.num_directions

    def direction_angles(self) -> np.ndarray:
        """Centre angle (rad) of every direction, as LaserScan angles: angle_min = phi_0."""
        return ray_angles(self.num_directions)
