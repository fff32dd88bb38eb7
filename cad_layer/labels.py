"""CAD label files and per-direction categories (design.md).

A label file holds one frame's accessible depth per direction: N_phi little-endian float64 values
in metres, raw, as the public CAD labelling tools write them (``<frame>.data``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

# What ends each direction; the metrics report accuracy per category.
CATEGORY_NAMES = ("free", "thin", "dynamic", "negative", "other")
FREE, THIN, DYNAMIC, NEGATIVE, OTHER = range(len(CATEGORY_NAMES))


def write_depths(path: str | Path, depths: np.ndarray) -> None:
    depths = np.asarray(depths, dtype=np.float64)
    if depths.ndim != 1 or not np.isfinite(depths).all() or (depths < 0).any():
        raise ValueError("depths must be a 1-D array of finite, non-negative metres")
    Path(path).write_bytes(depths.astype("<f8").tobytes())


def read_depths(path: str | Path, num_directions: int | None = None) -> np.ndarray:
    """Reads a label file; checks its size against ``num_directions`` when given."""
    raw = Path(path).read_bytes()
    if len(raw) % 8:
        raise ValueError(f"{path}: {len(raw)} bytes is not a whole number of float64 depths")
    depths = np.frombuffer(raw, dtype="<f8").astype(np.float64)
    if num_directions is not None and len(depths) != num_directions:
        raise ValueError(f"{path}: holds {len(depths)} directions, expected {num_directions}")
    if not np.isfinite(depths).all() or (depths < 0).any():
        raise ValueError(f"{path}: depths must be finite and non-negative")
    return depths
