"""What the obstacle layer publishes, as arrays: LaserScan ranges, an occupancy raster, the border.

Ray j is centred at phi_j = -pi + (j + 0.5) 2pi / N_phi in the sensor frame (design.md), so a
LaserScan has angle_min = phi_0, angle_increment = 2pi / N_phi and exactly N_phi ranges.
"""

from __future__ import annotations

import numpy as np

from cad_layer.grid import ray_angles  # noqa: F401  (one implementation; outputs' users import it from here)

FREE, OCCUPIED, UNKNOWN = 0, 100, -1


def polar(xy: np.ndarray, num_directions: int) -> tuple[np.ndarray, np.ndarray]:
    """(ray index, horizontal range) of points (..., >= 2: x, y first), ray j as ray_angles gives it."""
    angle = np.arctan2(xy[..., 1], xy[..., 0])
    index = np.floor((angle + np.pi) * (num_directions / (2 * np.pi))).astype(np.int64) % num_directions
    return index, np.hypot(xy[..., 0], xy[..., 1])


def known_mask(confidence: np.ndarray, min_confidence: float) -> np.ndarray:
    """Directions trusted enough to publish; the others are published as unknown (NaN / -1)."""
    return confidence >= min_confidence


def scan_ranges(depths: np.ndarray, known: np.ndarray, radius: float, use_inf: bool) -> np.ndarray:
    """LaserScan ranges (float32): the depth; free to R -> +inf when use_inf (REP 117) else R;
    untrusted -> NaN."""
    ranges = np.minimum(depths, radius).astype(np.float32)
    if use_inf:
        ranges[depths >= radius - 1e-6] = np.inf
    ranges[~known] = np.nan
    return ranges


class CellRays:
    """Each grid cell's range and ray index for cell centres given in the sensor frame ((..., 2)
    x, y): computed once per placement of the window and reused while the mount is static."""

    def __init__(self, cells_xy: np.ndarray, num_directions: int):
        self.num_directions = num_directions
        self.j, self.r = polar(cells_xy, num_directions)


def occupancy(depths: np.ndarray, known: np.ndarray, radius: float, cells: np.ndarray | CellRays) -> np.ndarray:
    """int8 occupancy of the cells (centres in the sensor frame, or their CellRays): free before
    the border, occupied from the border out to R, unknown beyond R and along untrusted rays."""
    rays = cells if isinstance(cells, CellRays) else CellRays(cells, len(depths))
    if rays.num_directions != len(depths):
        raise ValueError(f"cells were indexed for {rays.num_directions} rays, got {len(depths)} depths")
    r, j = rays.r, rays.j
    out = np.full(r.shape, UNKNOWN, np.int8)
    inside = (r <= radius) & known[j]
    border = np.minimum(depths, radius)[j]
    out[inside & (r < border)] = FREE
    out[inside & (r >= border) & (border < radius)] = OCCUPIED
    return out


def grid_cells(size_m: float, resolution: float) -> tuple[np.ndarray, float]:
    """Cell centres (H, W, 2) of a square window centred on the origin, and its origin corner."""
    cells = int(round(size_m / resolution))
    corner = -cells * resolution / 2
    centres = corner + (np.arange(cells) + 0.5) * resolution
    xx, yy = np.meshgrid(centres, centres)  # row = y, column = x, as nav_msgs/OccupancyGrid
    return np.stack([xx, yy], axis=-1), corner


def border_points(depths: np.ndarray, known: np.ndarray, radius: float) -> np.ndarray:
    """(N, 2) x, y of the border of each trusted direction that is not free to R."""
    angles = ray_angles(len(depths))
    keep = known & (depths < radius - 1e-6)
    return np.column_stack([depths[keep] * np.cos(angles[keep]), depths[keep] * np.sin(angles[keep])])
