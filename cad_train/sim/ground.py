"""The ground as a 2.5D height field with materials: roads, curbs, ramps, stairs, voids.

Heights are in metres in the world (odom) frame. A void cell (NaN surface) has no LiDAR return: a
pool or canal (its water level absorbs rays), or a drop with no bottom in reach (-inf).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cad_train.sim.raycast import HeightField, height_field

# Ground materials: SemanticKITTI class id and a remission range like the real scan's.
MATERIALS = {
    "road": (40, (0.12, 0.26)),
    "parking": (44, (0.15, 0.28)),
    "sidewalk": (48, (0.25, 0.36)),
    "other-ground": (49, (0.2, 0.35)),
    "terrain": (72, (0.28, 0.42)),
    "floor": (49, (0.3, 0.5)),
    "grass": (72, (0.35, 0.6)),  # low vegetation a robot drives through: see VEGETATION
    "puddle": (49, (0.0, 0.03)),  # shallow water on drivable ground: most rays glance off it
}
MATERIAL_IDS = {name: i for i, name in enumerate(MATERIALS)}
# Soft cover over the ground, in metres: returns come from blades up to this height above the
# surface, while the ground truth (the surface) stays drivable.
VEGETATION = {"grass": 0.25}
ABSORBED = {"puddle": 0.85}  # share of the returns a material loses (specular water)


@dataclass
class Ground:
    """Height field on a regular grid; cell (iy, ix) covers x0 + ix*res .. x0 + (ix+1)*res."""

    x0: float
    y0: float
    resolution: float
    surface: np.ndarray  # (ny, nx) float32, NaN = void
    void_floor: np.ndarray  # (ny, nx) float32, water level of void cells (-inf: bottomless)
    material: np.ndarray  # (ny, nx) uint8 index into MATERIALS

    @classmethod
    def flat(
        cls,
        x0: float,
        y0: float,
        x1: float,
        y1: float,
        resolution: float = 0.05,
        height: float = 0.0,
        material: str = "road",
    ) -> Ground:
        if not (x1 > x0 and y1 > y0 and resolution > 0):
            raise ValueError("Ground: need x1 > x0, y1 > y0 and a positive resolution")
        nx, ny = int(np.ceil((x1 - x0) / resolution)), int(np.ceil((y1 - y0) / resolution))
        return cls(
            x0,
            y0,
            resolution,
            np.full((ny, nx), height, np.float32),
            np.full((ny, nx), -np.inf, np.float32),
            np.full((ny, nx), MATERIAL_IDS[material], np.uint8),
        )

    @property
    def extent(self) -> tuple[float, float, float, float]:
        ny, nx = self.surface.shape
        return self.x0, self.y0, self.x0 + nx * self.resolution, self.y0 + ny * self.resolution

    def _cells(self, x0: float, y0: float, x1: float, y1: float) -> tuple[slice, slice]:
        """Cells whose centres lie in [x0, x1) x [y0, y1)."""
        ny, nx = self.surface.shape
        ix0 = int(np.clip(np.ceil((x0 - self.x0) / self.resolution - 0.5), 0, nx))
        ix1 = int(np.clip(np.ceil((x1 - self.x0) / self.resolution - 0.5), 0, nx))
        iy0 = int(np.clip(np.ceil((y0 - self.y0) / self.resolution - 0.5), 0, ny))
        iy1 = int(np.clip(np.ceil((y1 - self.y0) / self.resolution - 0.5), 0, ny))
        return slice(iy0, iy1), slice(ix0, ix1)

    def cell_centres(self, rows: slice, cols: slice) -> tuple[np.ndarray, np.ndarray]:
        xs = self.x0 + (np.arange(self.surface.shape[1])[cols] + 0.5) * self.resolution
        ys = self.y0 + (np.arange(self.surface.shape[0])[rows] + 0.5) * self.resolution
        return np.meshgrid(xs, ys)

    def fill(self, x0, y0, x1, y1, height: float, material: str | None = None) -> None:
        """A flat area (road, sidewalk, platform) at one height."""
        rows, cols = self._cells(x0, y0, x1, y1)
        self.surface[rows, cols] = height
        self.void_floor[rows, cols] = -np.inf
        if material:
            self.material[rows, cols] = MATERIAL_IDS[material]

    def ramp(self, x0, y0, x1, y1, h0: float, h1: float, axis: str = "x", material: str | None = None) -> None:
        """A plane rising linearly from h0 at the low edge to h1 at the high edge along `axis`."""
        rows, cols = self._cells(x0, y0, x1, y1)
        xs, ys = self.cell_centres(rows, cols)
        u = (xs - x0) / (x1 - x0) if axis == "x" else (ys - y0) / (y1 - y0)
        self.surface[rows, cols] = h0 + (h1 - h0) * np.clip(u, 0.0, 1.0)
        self.void_floor[rows, cols] = -np.inf
        if material:
            self.material[rows, cols] = MATERIAL_IDS[material]

    def stairs(
        self, x0, y0, x1, y1, h0: float, step_rise: float, step_run: float, axis: str = "x", material: str | None = None
    ) -> None:
        """Steps starting at h0 on the low edge, changing by step_rise (negative: down) every step_run."""
        rows, cols = self._cells(x0, y0, x1, y1)
        xs, ys = self.cell_centres(rows, cols)
        u = xs - x0 if axis == "x" else ys - y0
        self.surface[rows, cols] = h0 + step_rise * (np.floor(u / step_run) + 1)
        self.void_floor[rows, cols] = -np.inf
        if material:
            self.material[rows, cols] = MATERIAL_IDS[material]

    def void(self, x0, y0, x1, y1, floor: float = -np.inf) -> None:
        """No ground: water at `floor` (rays below it are absorbed) or a drop out of reach."""
        rows, cols = self._cells(x0, y0, x1, y1)
        self.surface[rows, cols] = np.nan
        self.void_floor[rows, cols] = floor

    def roughen(self, rng: np.random.Generator, amplitude: float = 0.01) -> None:
        """Uneven pavement and terrain: independent noise per cell, far below any step height."""
        self.surface += rng.uniform(-amplitude, amplitude, self.surface.shape).astype(np.float32)

    def height_at(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Surface height under points (NaN over voids and outside the field)."""
        ny, nx = self.surface.shape
        ix = np.floor((np.asarray(x) - self.x0) / self.resolution).astype(np.int64)
        iy = np.floor((np.asarray(y) - self.y0) / self.resolution).astype(np.int64)
        inside = (ix >= 0) & (ix < nx) & (iy >= 0) & (iy < ny)
        out = np.full(np.shape(ix), np.nan, np.float64)
        out[inside] = self.surface[iy[inside], ix[inside]]
        return out

    def material_at(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        ny, nx = self.surface.shape
        ix = np.clip(np.floor((np.asarray(x) - self.x0) / self.resolution).astype(np.int64), 0, nx - 1)
        iy = np.clip(np.floor((np.asarray(y) - self.y0) / self.resolution).astype(np.int64), 0, ny - 1)
        return self.material[iy, ix]

    def native(self) -> HeightField:
        return height_field(self.x0, self.y0, self.resolution, self.surface, self.void_floor)
