"""The simulator's LiDAR ray caster: the typed wrapper of its own native module, cad_train.sim._raycast
(built by the same CMake project; the runtime's cad_layer._native has no ray caster). The native
side checks shapes and dtypes and raises ValueError with the reason."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from cad_train.sim import _raycast

HeightField = _raycast._HeightField  # the ground as a height grid with a floor under its voids


class Hits(NamedTuple):
    ranges: np.ndarray  # (N,) float64 m, inf where nothing was hit within max_range
    cos_incidence: np.ndarray  # (N,) float32
    primitive_id: np.ndarray  # (N,) uint32: the box or cylinder row + 1, 0 for the ground or nothing
    kind: np.ndarray  # (N,) uint8: 0 none, 1 ground, 2 object, 3 absorbed (water, glass)


def height_field(x0: float, y0: float, resolution: float, surface: np.ndarray, void_floor: np.ndarray) -> HeightField:
    """`surface` and `void_floor` (ny, nx) heights in m; cell (iy, ix) starts at (x0 + ix * resolution,
    y0 + iy * resolution)."""
    return _raycast._HeightField(x0, y0, resolution, surface, void_floor)


def cast_rays(
    ground: HeightField,
    boxes: np.ndarray,
    cylinders: np.ndarray,
    origins: np.ndarray,
    directions: np.ndarray,
    max_range: float,
) -> Hits:
    """The first hit of each ray (origins and unit directions (N, 3), world frame) among the ground,
    `boxes` (M, 8: cx, cy, yaw, hx, hy, z0, z1, object_id) and `cylinders` (K, 6: cx, cy, radius, z0,
    z1, object_id)."""
    return Hits(*_raycast._cast_rays(ground, boxes, cylinders, origins, directions, max_range))
