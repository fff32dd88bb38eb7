"""CAD label files and per-direction categories (design.md).

A label file holds one frame's accessible depth per direction: N_phi little-endian float64 values
in metres, raw, as the public CAD labelling tools write them (``<frame>.data``).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

# What ends each direction; the metrics report accuracy per category.
CATEGORY_NAMES = ("free", "thin", "dynamic", "negative", "other")
FREE, THIN, DYNAMIC, NEGATIVE, OTHER = range(len(CATEGORY_NAMES))


def _umask() -> int:
    mask = os.umask(0o022)  # reading it means setting it: set it back at once
    os.umask(mask)
    return mask


UMASK = _umask()


def write_atomic(path: str | Path, data: bytes) -> None:
    """Writes a file whole or not at all: a temporary file beside it, flushed to disk, then renamed
    over it. A full disk or a crash leaves the old file (or none), never a half-written one."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            # mkstemp makes the file 0600; give it the mode open() would have (the old file's, or the umask's)
            os.fchmod(f.fileno(), path.stat().st_mode & 0o7777 if path.exists() else 0o666 & ~UMASK)
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_depths(path: str | Path, depths: np.ndarray) -> None:
    depths = np.asarray(depths, dtype=np.float64)
    if depths.ndim != 1 or not np.isfinite(depths).all() or (depths < 0).any():
        raise ValueError("depths must be a 1-D array of finite, non-negative metres")
    write_atomic(path, depths.astype("<f8").tobytes())


def write_categories(path: str | Path, categories: np.ndarray) -> None:
    """The category sidecar (``<frame>.category``): one uint8 code per direction (CATEGORY_NAMES)."""
    categories = np.asarray(categories)
    if categories.ndim != 1 or categories.size and (categories.min() < 0 or categories.max() >= len(CATEGORY_NAMES)):
        raise ValueError(f"categories must be a 1-D array of codes 0..{len(CATEGORY_NAMES) - 1}")
    write_atomic(path, categories.astype(np.uint8).tobytes())


def read_categories(path: str | Path, num_directions: int | None = None) -> np.ndarray:
    return parse_categories(Path(path).read_bytes(), num_directions, path)


def parse_categories(raw: bytes, num_directions: int | None = None, where: str | Path = "categories") -> np.ndarray:
    """A category sidecar's bytes; `where` names it in errors."""
    codes = np.frombuffer(raw, dtype=np.uint8).copy()
    if num_directions is not None and len(codes) != num_directions:
        raise ValueError(f"{where}: holds {len(codes)} categories, expected {num_directions}")
    if codes.size and codes.max() >= len(CATEGORY_NAMES):
        raise ValueError(f"{where}: category codes must be 0..{len(CATEGORY_NAMES) - 1}")
    return codes


def read_depths(path: str | Path, num_directions: int | None = None) -> np.ndarray:
    """Reads a label file; checks its size against ``num_directions`` when given."""
    return parse_depths(Path(path).read_bytes(), num_directions, path)


def parse_depths(raw: bytes, num_directions: int | None = None, where: str | Path = "depths") -> np.ndarray:
    """A label file's bytes; `where` names it in errors."""
    if len(raw) % 8:
        raise ValueError(f"{where}: {len(raw)} bytes is not a whole number of float64 depths")
    depths = np.frombuffer(raw, dtype="<f8").astype(np.float64)
    if num_directions is not None and len(depths) != num_directions:
        raise ValueError(f"{where}: holds {len(depths)} directions, expected {num_directions}")
    if not np.isfinite(depths).all() or (depths < 0).any():
        raise ValueError(f"{where}: depths must be finite and non-negative")
    return depths


CONFIDENCE_SUFFIX = ".confidence"  # beside an auto-label: float32 per direction in [0, 1] (cad-train autolabel)


def write_confidence(path: str | Path, confidence: np.ndarray) -> None:
    values = np.asarray(confidence, np.float64)
    if values.ndim != 1 or not np.isfinite(values).all() or (values < 0).any() or (values > 1).any():
        raise ValueError(f"{path}: confidences must be finite and within [0, 1]")
    write_atomic(path, values.astype("<f4").tobytes())


def read_confidence(path: str | Path, num_directions: int | None = None) -> np.ndarray:
    """A .confidence sidecar (float32 per direction)."""
    values = np.fromfile(path, "<f4")
    if num_directions is not None and len(values) != num_directions:
        raise ValueError(f"{path}: {len(values)} confidences, expected {num_directions}")
    return values.astype(np.float64)
