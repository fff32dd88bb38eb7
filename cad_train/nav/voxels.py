"""An STVL-like decaying voxel layer: marks in 3D, clears by the sensor's frustum, decays.

spatio_temporal_voxel_layer keeps voxels of the points between a minimum and a maximum obstacle
height (in the robot's flat ground frame), removes the voxels inside the sensor's measurement
frustum that the newest cloud does not mark again, and lets every voxel expire `decay` seconds
after it was last marked. The costmap is the union of the occupied columns. Voxels below the
sensor's lowest beam near the robot are outside the frustum: they stay until they decay, as in
STVL.
"""

from __future__ import annotations

import numpy as np
from pydantic import Field

from cad_train.common.strict import Strict
from cad_train.nav.costmap import OdomRaster

_BITS = 21  # per axis in the packed voxel key
_OFFSET = 1 << (_BITS - 1)


class VoxelParams(Strict):
    voxel_size: float = Field(0.1, gt=0)
    min_obstacle_height: float = Field(0.3, description="m above the ground; the tuned height band's")
    max_obstacle_height: float = Field(1.0, description="m; the vehicle height")
    decay: float = Field(5.0, gt=0, description="s a voxel lives after it was last marked")
    clearing_range: float = Field(10.0, gt=0, description="m; the frustum's far end")
    min_range: float = Field(0.5, ge=0, description="m; the frustum's near end")
    fov_deg: tuple[float, float] = Field((-15.0, 15.0), description="the sensor's vertical field of view")


def _pack(ijk: np.ndarray) -> np.ndarray:
    v = ijk.astype(np.int64) + _OFFSET
    return (v[:, 0] << (2 * _BITS)) | (v[:, 1] << _BITS) | v[:, 2]


def _unpack(keys: np.ndarray) -> np.ndarray:
    mask = (1 << _BITS) - 1
    return np.stack([(keys >> (2 * _BITS)) & mask, (keys >> _BITS) & mask, keys & mask], 1) - _OFFSET


class VoxelLayer:
    def __init__(self, params: VoxelParams | None = None):
        self.p = params or VoxelParams()
        self.keys = np.zeros(0, np.int64)
        self.stamps = np.zeros(0, np.float64)

    def update(self, xyz: np.ndarray, sensor: np.ndarray, t: float) -> None:
        """`xyz` (N, 3): points with x, y in odom and z above the robot's ground; `sensor` (3,) the
        LiDAR's origin in the same frame."""
        p = self.p
        height = xyz[:, 2]
        band = np.isfinite(xyz).all(axis=1) & (height >= p.min_obstacle_height) & (height <= p.max_obstacle_height)
        marked = np.unique(_pack(np.floor(xyz[band] / p.voxel_size)))
        alive = self.stamps > t - p.decay
        keys, stamps = self.keys[alive], self.stamps[alive]
        centres = (_unpack(keys) + 0.5) * p.voxel_size
        rel = centres - sensor
        ranges = np.hypot(rel[:, 0], rel[:, 1])
        elevation = np.degrees(np.arctan2(rel[:, 2], np.maximum(ranges, 1e-6)))
        in_frustum = (
            (ranges >= p.min_range)
            & (ranges <= p.clearing_range)
            & (elevation >= p.fov_deg[0])
            & (elevation <= p.fov_deg[1])
        )
        keep = ~in_frustum & ~np.isin(keys, marked)
        self.keys = np.concatenate([keys[keep], marked])
        self.stamps = np.concatenate([stamps[keep], np.full(len(marked), t)])

    def raster(self, like: OdomRaster) -> OdomRaster:
        out = OdomRaster(like.x0, like.y0, np.zeros_like(like.lethal), like.resolution)
        centres = (_unpack(self.keys)[:, :2] + 0.5) * self.p.voxel_size
        rows, cols, inside = out.index(centres)
        out.lethal[rows[inside], cols[inside]] = True
        return out
