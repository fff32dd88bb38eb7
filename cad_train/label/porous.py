"""Returns that beams of the recording passed beneath: grass blades, not rocks or kerbs.

cad-sim's grass (and real grass) returns from blades up to 0.25 m above the ground, while other
beams of the same sweep go through the gaps to the ground behind. So below a blade's return some
ray passed on. Nothing passes below a rock's face or a kerb's top: beams end there. The lowest
height at which any ray crossed each small column of the map (short of the last stretch before
its own return, which skims what it ends on) tells the two apart. Only a layer just above that
lowest pass counts: a pole's top stays, though rays pass beside its foot in the same column.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

STEP = 0.05  # m between samples along a ray


@dataclass(frozen=True)
class PorousSettings:
    column: float = 0.1  # m: the columns rays are followed through
    top: float = 0.3  # m above a column's lowest pass: the layer of blades (0 turns the test off)
    # m: a ray this far under a return passed beneath it (ground noise stays). 5 cm until stop 48: the
    # trail's far blades, which the next sweep's ring crosses 4 cm beneath, stood as obstacles.
    below: float = 0.03
    end_margin: float = 0.3  # m of a ray before its return that does not count


class _Columns:
    def __init__(self, x0: float, y0: float, width: float, height: float, column: float):
        self.x0, self.y0, self.v = x0, y0, column
        self.nx, self.ny = int(np.ceil(width / column)), int(np.ceil(height / column))

    def index(self, xyz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        ix = np.floor((xyz[:, 0] - self.x0) / self.v).astype(np.int64)
        iy = np.floor((xyz[:, 1] - self.y0) / self.v).astype(np.int64)
        inside = (ix >= 0) & (ix < self.nx) & (iy >= 0) & (iy < self.ny)
        return np.clip(iy, 0, self.ny - 1) * self.nx + np.clip(ix, 0, self.nx - 1), inside


def lowest_passes(columns: _Columns, origins, clouds, s: PorousSettings, max_rays: int, reach: float) -> np.ndarray:
    """Per column, the lowest height at which a ray of any frame crossed it (inf: none did). Only
    the stretch of each ray within `top` + 0.3 m of its end's height is followed (higher up it
    passes over blades anyway), up to `max_rays` rays per frame and rays up to `reach` m long."""
    lowest = np.full(columns.nx * columns.ny, np.inf)
    rng = np.random.default_rng(1)
    for origin, cloud in zip(origins, clouds, strict=True):
        rays = cloud if len(cloud) <= max_rays else cloud[rng.choice(len(cloud), max_rays, replace=False)]
        offsets = rays - origin
        length = np.linalg.norm(offsets, axis=1)
        drop = origin[2] - rays[:, 2]
        tail = np.where(drop > 0, (s.top + 0.3) / np.maximum(drop, 1e-6) * length, length)
        use = (length > s.end_margin + STEP) & (length <= reach)
        offsets, length, tail = offsets[use], length[use], np.minimum(tail[use], length[use])
        if not len(length):
            continue
        ray, d = _tail_samples(length, tail, s.end_margin)
        samples = origin + offsets[ray] * (d / length[ray])[:, None]
        flat, inside = columns.index(samples)
        np.minimum.at(lowest, flat[inside], samples[inside, 2])
    return lowest


def _tail_samples(length: np.ndarray, tail: np.ndarray, end_margin: float) -> tuple[np.ndarray, np.ndarray]:
    """(ray, distance) of the samples STEP apart along each ray's last `tail` m, short of its last
    `end_margin`: ragged, one ray's run after another (a grid as wide as the longest tail held
    about three times the samples kept, the rest past their ray's end)."""
    start = length - tail
    limit = length - end_margin
    count = np.clip(np.ceil((limit - start) / STEP).astype(np.int64) + 1, 0, None)  # one spare, masked below
    ray = np.repeat(np.arange(len(length)), count)
    k = np.arange(len(ray)) - np.repeat(np.cumsum(count) - count, count)
    d = start[ray] + k * STEP
    keep = d < limit[ray]
    return ray[keep], d[keep]


class RayPasses:
    """The lowest height at which a ray of the recording crossed each column of a map spanning
    size = (width, height) m from (x0, y0) (lowest_passes)."""

    def __init__(self, x0: float, y0: float, size: tuple[float, float], origins, clouds, s: PorousSettings,
                 max_rays: int, reach: float):  # fmt: skip
        self.columns = _Columns(x0, y0, size[0], size[1], s.column)
        self.lowest = lowest_passes(self.columns, origins, clouds, s, max_rays, reach)

    def under(self, points: np.ndarray) -> np.ndarray:
        """The lowest pass in each point's column (inf: none crossed it)."""
        flat, _ = self.columns.index(points)
        return self.lowest[flat]


def porous_points(points: np.ndarray, under: np.ndarray, s: PorousSettings) -> np.ndarray:
    """Which `points` (the clouds' concatenation, odom frame) rays passed beneath: between `below`
    and `top` above their column's lowest pass (`under`, RayPasses.under)."""
    if s.top <= 0:
        return np.zeros(len(points), bool)
    return (points[:, 2] > under + s.below) & (points[:, 2] < under + s.top)
