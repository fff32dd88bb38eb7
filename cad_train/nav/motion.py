"""Moving obstacles read off the costmap, as costmap_converter's CostmapToDynamicObstacles feeds
TEB: small blobs of lethal cells are tracked from one costmap update to the next, and those that
move get a velocity, so the planner can keep its arcs clear of where they are going rather than
of where they were. It sees nothing but the costmap, so every method gets the same treatment.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydantic import Field
from scipy import ndimage

from cad_train.common.strict import Strict


class MotionParams(Strict):
    max_extent: float = Field(1.2, gt=0, description="m; a blob larger than this is a wall or a car, never tracked")
    max_speed: float = Field(2.0, gt=0, description="m/s; a match implying more is a different blob")
    gate: float = Field(0.4, ge=0, description="m a blob may move beyond max_speed * dt and still match")
    moving: float = Field(0.5, gt=0, description="m/s; a track slower is static (a walker does 0.8-1.3)")
    smoothing: float = Field(0.5, gt=0, le=1, description="weight of the newest velocity estimate")
    confirm: int = Field(3, ge=1, description="consistent matches in a row before a track's velocity counts")
    agree: float = Field(0.5, gt=0, description="m/s a velocity estimate may differ from the track's and be consistent")
    min_radius: float = Field(0.25, gt=0, description="m; a person is at least this wide")
    remember: float = Field(5.0, ge=0, description="s a track stays a walker after it last moved")
    join: int = Field(2, ge=0, description="cells; marks this close are one blob (a dotted wall is one wall)")


@dataclass
class Track:
    centre: np.ndarray  # (2,) odom frame, when last seen
    velocity: np.ndarray  # (2,) m/s
    radius: float  # m, the blob's half extent
    seen: float  # s, time of the costmap it was last matched in
    matches: int = 0  # consistent matches in a row
    walker_until: float = -1.0  # s; seen moving lately: a person who stops is still a person for a while


@dataclass
class Moving:
    """The walkers, as arrays: centres (K, 2) at time `t`, velocities (K, 2), radii (K,)."""

    centres: np.ndarray
    velocities: np.ndarray
    radii: np.ndarray
    t: float

    def at(self, tau: np.ndarray) -> np.ndarray:
        """Predicted centres (K, T, 2) `tau` (T,) seconds after `t`."""
        return self.centres[:, None, :] + self.velocities[:, None, :] * np.asarray(tau)[None, :, None]


class MotionTracker:
    def __init__(self, params: MotionParams | None = None):
        self.p = params or MotionParams()
        self.tracks: list[Track] = []
        self._source = None  # the costmap last read (each output of a method is a new one)

    def update(self, raster, rows: slice, cols: slice, centres: np.ndarray, t: float) -> None:
        """Read the window (rows, cols) of a costmap (an OdomRaster), whose cell centres the caller
        has (raster.centres(rows, cols)), at time t; a costmap already read is skipped (the planner
        runs every period, the method's output comes when it comes)."""
        if raster is self._source:
            return
        self._source = raster
        blobs = _blobs(raster.lethal[rows, cols], centres, raster.resolution, self.p)
        self.tracks = self._associate(blobs, t)

    def _associate(self, blobs: list[tuple[np.ndarray, float]], t: float) -> list[Track]:
        p, fresh, taken = self.p, [], set()
        for centre, radius in blobs:
            best, best_d = None, np.inf
            for k, track in enumerate(self.tracks):
                if k in taken:
                    continue
                dt = t - track.seen
                d = float(np.hypot(*(centre - track.centre)))
                if dt > 0 and d <= p.max_speed * dt + p.gate and d < best_d:
                    best, best_d = k, d
            if best is None:
                fresh.append(Track(centre, np.zeros(2), radius, t))
                continue
            taken.add(best)
            old = self.tracks[best]
            measured = (centre - old.centre) / (t - old.seen)
            if old.matches == 0:
                velocity, matches = measured, 1
            else:
                # Fragments of a wall that flicker match each other with velocities that jump about;
                # a walker's estimates agree from one costmap to the next.
                agrees = np.hypot(*(measured - old.velocity)) <= p.agree + 0.3 * np.hypot(*old.velocity)
                velocity = p.smoothing * measured + (1 - p.smoothing) * old.velocity
                matches = old.matches + 1 if agrees else 1
            until = t + p.remember if matches >= p.confirm and np.hypot(*velocity) >= p.moving else old.walker_until
            fresh.append(Track(centre, velocity, max(radius, old.radius * 0.5), t, matches, until))
        return fresh

    def moving(self) -> Moving:
        """The walkers: tracks seen moving, with their velocity (zero while they stand)."""
        p = self.p
        keep = [k for k in self.tracks if k.walker_until >= k.seen]
        t = max((k.seen for k in keep), default=0.0)
        velocities = [k.velocity if np.hypot(*k.velocity) >= p.moving else np.zeros(2) for k in keep]
        return Moving(
            np.array([k.centre + v * (t - k.seen) for k, v in zip(keep, velocities, strict=True)]).reshape(-1, 2),
            np.array(velocities).reshape(-1, 2),
            np.array([max(k.radius, p.min_radius) for k in keep]),
            t,
        )


def _blobs(lethal: np.ndarray, centres: np.ndarray, resolution: float, p: MotionParams):
    """(centre, half extent) of each group of lethal cells (cells within `join` of each other are
    one group) no larger than max_extent."""
    joined = ndimage.binary_dilation(lethal, iterations=p.join) if p.join else lethal
    labels, _ = ndimage.label(joined, structure=np.ones((3, 3), bool))
    labels = np.where(lethal, labels, 0)
    out = []
    for k, found in enumerate(ndimage.find_objects(labels), start=1):
        if found is None:
            continue
        rows, cols = found
        if max(rows.stop - rows.start, cols.stop - cols.start) * resolution > p.max_extent:
            continue
        cells = centres[rows, cols][labels[rows, cols] == k]
        centre = cells.mean(axis=0)
        radius = float(np.max(np.hypot(*(cells - centre).T))) + 0.5 * resolution
        out.append((centre, radius))
    return out
