"""The geometric baselines users run today, on the same frames and directions as CAD.

HeightBand: pointcloud_to_laserscan's semantics. Points whose height above the ground lies in
[min_height, max_height] (z in the ground frame below the LiDAR, levelled by the mount's tilt: a
flat-ground assumption, as a base_footprint target frame gives), the nearest horizontal range per angle bin, R
where none. Optionally on the merge of the current and history clouds (moved into the current frame).

PolarGroundFit: the nearest non-ground point after a polar-bin ground fit. Along each direction the
ground height is tracked outward bin by bin from the vehicle's footprint: a bin whose lowest point
continues the ground (within a slope allowance) updates it, a bin that drops further than
`drop_height` below it is a negative obstacle, and any point between `obstacle_height` above the
ground and the vehicle height blocks. This sees curbs, drops and slopes the way a hand-tuned
ground segmentation does.
"""

from __future__ import annotations

import contextlib
import functools
import os
import sys

import numpy as np
from pydantic import Field

from cad_layer.grid import GridSpec
from cad_layer.outputs import polar
from cad_train.common.profiles import VehicleProfile
from cad_train.common.strict import Strict
from cad_train.data.frames import to_current_frame


class BaselineParams(Strict):
    merged_frames: int = Field(0, ge=0, description="history clouds merged into the current one")

    @property
    def num_frames(self) -> int:
        return self.merged_frames + 1

    def merged_points(self, frames, poses, model_frame: np.ndarray) -> np.ndarray:
        """Finite xyz of the current cloud and its merged history, in the current ground frame."""
        n = self.num_frames
        xyz = np.concatenate(to_current_frame(frames[:n], poses[:n], model_frame))
        return xyz[np.isfinite(xyz).all(axis=1)]


def nearest_per_direction(index: np.ndarray, ranges: np.ndarray, grid: GridSpec) -> np.ndarray:
    depths = np.full(grid.num_directions, grid.radius)
    np.minimum.at(depths, index, np.minimum(ranges, grid.radius))
    return depths


class HeightBand(BaselineParams):
    kind: str = "height-band"
    min_height: float = Field(0.15, description="m above the ground (pointcloud_to_laserscan min_height)")
    max_height: float | None = Field(None, description="m above the ground; the vehicle height when None")
    range_min: float = Field(0.0, ge=0)

    def predict(self, frames, poses, vehicle: VehicleProfile, grid: GridSpec, model_frame):
        xyz = self.merged_points(frames, poses, model_frame)
        height = xyz[:, 2]
        top = vehicle.vehicle_height if self.max_height is None else self.max_height
        index, ranges = polar(xyz, grid.num_directions)
        keep = (height >= self.min_height) & (height <= top) & (ranges >= self.range_min)
        return nearest_per_direction(index[keep], ranges[keep], grid)


class PolarGroundFit(BaselineParams):
    kind: str = "ground-fit"
    obstacle_height: float = Field(0.15, gt=0, description="m above the fitted ground that blocks")
    drop_height: float = Field(0.2, gt=0, description="m below the fitted ground that is a drop")
    max_slope: float = Field(0.15, ge=0, description="ground rise or fall per metre still followed")
    bin_size: float = Field(0.25, gt=0, description="radial bin (m)")

    def predict(self, frames, poses, vehicle: VehicleProfile, grid: GridSpec, model_frame):
        radius, num_directions = grid.radius, grid.num_directions
        xyz = self.merged_points(frames, poses, model_frame)
        direction, ranges = polar(xyz, num_directions)
        keep = ranges < radius
        direction, ranges, z = direction[keep], ranges[keep], xyz[keep, 2]
        ring = (ranges / self.bin_size).astype(np.int64)
        order = np.argsort(ring, kind="stable")
        direction, ranges, z, ring = direction[order], ranges[order], z[order], ring[order]
        starts = np.searchsorted(ring, np.arange(int(np.ceil(radius / self.bin_size)) + 1))

        depths = np.full(num_directions, radius)
        ground = np.zeros(num_directions)  # height of the last ground bin, from the footprint out
        ground_at = np.zeros(num_directions)  # its range
        for i in range(len(starts) - 1):
            sl = slice(starts[i], starts[i + 1])
            d, r, h = direction[sl], ranges[sl], z[sl]
            if d.size == 0:
                continue
            open_ = depths[d] >= radius  # directions not yet blocked
            allowance = self.max_slope * (r - ground_at[d])
            above = h - ground[d]
            blocking = (above > self.obstacle_height + allowance) & (h < vehicle.vehicle_height + ground[d])
            np.minimum.at(depths, d[blocking & open_], r[blocking & open_])
            lowest = np.full(num_directions, np.inf)
            np.minimum.at(lowest, d, h)
            seen = np.isfinite(lowest) & (depths >= radius)
            reach = self.max_slope * (i * self.bin_size - ground_at)
            drop = seen & (lowest < ground - self.drop_height - reach)
            depths[drop] = np.minimum(depths[drop], ground_at[drop] + self.bin_size / 2)  # the edge
            follow = seen & ~drop & (lowest <= ground + self.obstacle_height + reach)
            ground[follow], ground_at[follow] = lowest[follow], (i + 0.5) * self.bin_size
        return depths


class PatchworkPlusPlus(BaselineParams):
    """Patchwork++ (`pypatchworkpp`, Lim et al.'s ground segmentation) turned into CAD rays: the nearest
    point it does not call ground that stands `obstacle_height` to the vehicle height above the ground
    it found nearest in that direction (polar cells of 1 m, carried outward where a cell has none).
    It sees obstacles on slopes; it has no notion of a drop."""

    kind: str = "patchwork++"
    obstacle_height: float = Field(0.15, gt=0, description="m above the local Patchwork++ ground that blocks")
    min_range: float = Field(0.3, ge=0, description="Patchwork++'s min_range (m; its default 2.7 suits cars only)")

    def predict(self, frames, poses, vehicle: VehicleProfile, grid: GridSpec, model_frame):
        radius, num_directions = grid.radius, grid.num_directions
        xyz = self.merged_points(frames, poses, model_frame)
        height = float(np.asarray(model_frame)[2, 3])  # the sensor above the ground frame's origin
        level = np.c_[xyz[:, :2], xyz[:, 2] - height, np.zeros(len(xyz))]  # Patchwork++: a level sensor at 0
        segmenter = _patchwork(round(height, 3), self.min_range, radius + 5.0)
        segmenter.estimateGround(level)
        ground = np.zeros(len(xyz), bool)
        ground[np.asarray(segmenter.getGroundIndices(), np.int64)] = True
        index, ranges = polar(xyz, num_directions)
        rings = int(np.ceil(radius)) + 1
        cell = index * rings + np.minimum(ranges.astype(np.int64), rings - 1)
        count = np.bincount(cell[ground], minlength=num_directions * rings).reshape(num_directions, rings)
        total = np.bincount(cell[ground], xyz[ground, 2], minlength=num_directions * rings)
        local = np.where(count > 0, total.reshape(num_directions, rings) / np.maximum(count, 1), np.nan)
        # carry the last ground height outward along each direction; the flat ground before any
        filled = np.where(np.isnan(local), -1, np.arange(rings)[None, :])
        last = np.maximum.accumulate(filled, axis=1)
        local = np.where(last >= 0, np.take_along_axis(np.nan_to_num(local), np.maximum(last, 0), axis=1), 0.0)
        above = xyz[:, 2] - local.reshape(-1)[cell]
        keep = ~ground & (above > self.obstacle_height) & (above < vehicle.vehicle_height)
        return nearest_per_direction(index[keep], ranges[keep], grid)


@functools.lru_cache(maxsize=8)
def _patchwork(sensor_height: float, min_range: float, max_range: float):
    try:
        import pypatchworkpp
    except ImportError:
        raise ValueError("the patchwork++ baseline needs pypatchworkpp (pip install '.[train]')") from None
    params = pypatchworkpp.Parameters()
    params.verbose, params.sensor_height, params.min_range, params.max_range = (
        False,
        sensor_height,
        min_range,
        max_range,
    )
    with _quiet_stdout():  # its constructor prints a line on C++'s stdout
        return pypatchworkpp.patchworkpp(params)


@contextlib.contextmanager
def _quiet_stdout():
    sys.stdout.flush()
    saved = os.dup(1)
    with open(os.devnull, "wb") as null:
        os.dup2(null.fileno(), 1)
    try:
        yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)


BASELINES = {"height-band": HeightBand, "ground-fit": PolarGroundFit, "patchwork++": PatchworkPlusPlus}


def baseline_from_dict(params: dict) -> HeightBand | PolarGroundFit | PatchworkPlusPlus:
    kind = params.get("kind")
    if kind not in BASELINES:
        raise ValueError(f"unknown baseline {kind!r}; known: {sorted(BASELINES)}")
    return BASELINES[kind](**params)
