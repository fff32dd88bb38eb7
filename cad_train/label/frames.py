"""What the labelling app edits: one KITTI-layout sequence, its frames placed by pose, and the CAD
label of each frame (read, pre-filled, carried to the next frame, saved).

Nothing here knows HTTP; the server (cad_train/label/server.py) only converts.
"""

from __future__ import annotations

import hashlib
import json
import threading
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cad_layer import GridSpec
from cad_layer.ground import crop_ego_body
from cad_layer.mount_check import ground_plane
from cad_layer.outputs import polar, ray_angles
from cad_train.common.profiles import UGV, VehicleProfile
from cad_train.data.kitti import Sequence, resample_directions, sequence_vehicle
from cad_train.data.labels import (
    CATEGORY_NAMES,
    CONFIDENCE_SUFFIX,
    FREE,
    OTHER,
    parse_categories,
    parse_depths,
    write_atomic,
    write_categories,
    write_depths,
)

NO_REVISION = "none"  # the revision of a frame that has no label file yet
CLOUD_MARGIN = 5.0  # m of points kept beyond the grid's radius (context for the eye)
CACHED_FRAMES = 16
# The ground under a point: the lowest return 1 to 4 polar cells (0.25 m each) nearer, per 0.5 deg.
WAY_DIRECTIONS, WAY_STEP, WAY_BINS, WAY_BEHIND = 720, 0.25, 96, 4
WAY_RISE = 0.3  # m; the ground may step up this much from one cell to the next (a curb), not more
WAY_FIRST = 0.15  # m: a direction's first cell is ground if its lowest return is this near the plane


class Conflict(Exception):
    """The frame's label changed on disk since the editor read it (another tab, another tool)."""

    def __init__(self, current: str):
        super().__init__(f"the label was saved elsewhere since it was read (now revision {current})")
        self.current = current


@dataclass
class Label:
    depths: np.ndarray  # (N,) m, within [0, radius]
    categories: np.ndarray  # (N,) uint8, CATEGORY_NAMES
    source: str  # "labels" (a file), or the pre-fill's name
    revision: str  # of the file on disk: NO_REVISION when there is none
    confidence: np.ndarray | None = None  # (N,) in [0, 1]: an auto-label's sidecar, None when there is none

    def as_dict(self) -> dict:
        return {
            "depths": [round(float(d), 4) for d in self.depths],
            "categories": [int(c) for c in self.categories],
            "source": self.source,
            "revision": self.revision,
            "confidence": None if self.confidence is None else [round(float(c), 3) for c in self.confidence],
        }


def _revision(data: bytes, categories: bytes) -> str:
    return hashlib.sha256(data + b"|" + categories).hexdigest()[:16]


class LabelSession:
    """One sequence under edit. `prefill(frames, poses, vehicle, mount) -> depths` (a cad-eval
    method's predict) gives the border of frames that have no label file; None starts them free."""

    def __init__(
        self,
        sequence: Sequence,
        grid: GridSpec,
        prefill=None,
        prefill_name: str = "free",
        history: int = 2,
        vehicle: VehicleProfile | None = None,
        ego_box: tuple[float, float, float, float] | None = None,
    ):
        if grid.num_directions < 8:
            raise ValueError(f"num_directions must be at least 8, got {grid.num_directions}")
        self.sequence = sequence
        self.num_directions, self.radius = grid.num_directions, float(grid.radius)
        self.prefill, self.prefill_name = prefill, prefill_name if prefill is not None else "free"
        self.history = history
        self.ego_box = ego_box  # the vehicle's own returns, cropped from every scan (cad_layer.ground)
        known = sequence_vehicle(sequence, None)
        if vehicle is not None and known is not None and known.name != vehicle.name:
            raise ValueError(
                f"{sequence.path}: its labels follow the {known.name} profile (cad/meta.json), not {vehicle.name}"
            )
        self.mount = sequence.mount  # raises early when the mount is unknown
        self.model_frame = self.mount.model_frame()
        height = self.mount.height
        self.vehicle = (vehicle or known or UGV).with_sensor_height(height)
        self.poses = sequence.poses
        self.angles = ray_angles(self.num_directions)
        self.cad_dir = sequence.path / "cad"
        self._lock = threading.Lock()
        self._clouds: OrderedDict[int, np.ndarray] = OrderedDict()
        self._prefills: dict[int, np.ndarray] = {}

    # --- frames ------------------------------------------------------------------------------
    def __len__(self) -> int:
        return len(self.sequence)

    def check_index(self, index: int) -> int:
        if not 0 <= index < len(self):
            raise IndexError(f"frame {index} does not exist (0..{len(self) - 1})")
        return index

    def name(self, index: int) -> str:
        return self.sequence.scans[index].stem

    def labelled(self) -> list[bool]:
        return [self._data_path(i).exists() for i in range(len(self))]

    def summary(self) -> dict:
        labelled = self.labelled()
        return {
            "sequence": self.sequence.name,
            "frames": [{"index": i, "name": self.name(i), "labelled": done} for i, done in enumerate(labelled)],
            "labelled": int(sum(labelled)),
            "num_directions": self.num_directions,
            "radius": self.radius,
            "step_height": self.vehicle.step_height,
            "vehicle_height": self.vehicle.vehicle_height,
            "categories": list(CATEGORY_NAMES),
            "prefill": self.prefill_name,
            "history": self.history,
        }

    def _history(self, index: int) -> list[int]:
        return [max(index - k, 0) for k in range(self.history + 1)]

    def cloud(self, index: int) -> np.ndarray:
        """(M, 5) float32: x, y, z in the current frame's sensor frame, height above the ground
        (heights_over_the_way), and the age (0 current, k the k-th history frame), within the radius and a
        margin."""
        self.check_index(index)
        with self._lock:
            if index in self._clouds:
                self._clouds.move_to_end(index)
                return self._clouds[index]
        to_current = np.linalg.inv(self.poses[index])
        parts = []
        for age, j in enumerate(dict.fromkeys(self._history(index))):
            scan = self._scan(j)[:, :3].astype(np.float64)
            scan = scan[np.isfinite(scan).all(axis=1)]
            placed = scan @ (to_current @ self.poses[j])[:3, :3].T + (to_current @ self.poses[j])[:3, 3]
            keep = np.hypot(placed[:, 0], placed[:, 1]) <= self.radius + CLOUD_MARGIN
            parts.append(np.column_stack([placed[keep], np.full(keep.sum(), age)]))
        points = np.concatenate(parts)
        flat = points[:, :3] @ self.model_frame[2, :3] + self.model_frame[2, 3]  # above the mount's plane
        height = heights_over_the_way(points[:, :2], flat)
        cloud = np.column_stack([points[:, :3], height, points[:, 3]]).astype(np.float32)
        with self._lock:
            self._clouds[index] = cloud
            while len(self._clouds) > CACHED_FRAMES:
                self._clouds.popitem(last=False)
        return cloud

    def _scan(self, index: int) -> np.ndarray:
        return crop_ego_body(self.sequence.scan(index), self.ego_box)

    # --- labels ------------------------------------------------------------------------------
    def _data_path(self, index: int) -> Path:
        return self.cad_dir / f"{self.name(index)}.data"

    def _category_path(self, index: int) -> Path:
        return self.cad_dir / f"{self.name(index)}.category"

    def _on_disk(self, index: int) -> tuple[bytes, bytes] | None:
        data = self._data_path(index)
        if not data.exists():
            return None
        category = self._category_path(index)
        return data.read_bytes(), category.read_bytes() if category.exists() else b""

    def revision(self, index: int) -> str:
        raw = self._on_disk(self.check_index(index))
        return NO_REVISION if raw is None else _revision(*raw)

    def label(self, index: int) -> Label:
        """The frame's label file, or the pre-fill; ValueError for a file this session cannot edit."""
        self.check_index(index)
        with self._lock:
            raw = self._on_disk(index)
        if raw is None:
            depths = self._prefilled(index)
            return Label(depths, self._free_or_other(depths), self.prefill_name, NO_REVISION)
        # parsed from the bytes the revision is of: one read, and a file saved meanwhile cannot mix in
        n = self.num_directions
        depths = np.minimum(parse_depths(raw[0], n, self._data_path(index)), self.radius)
        categories = parse_categories(raw[1], n, self._category_path(index)) if raw[1] else self._free_or_other(depths)
        return Label(depths, categories, "labels", _revision(*raw), self._confidence(index))

    def _confidence_path(self, index: int) -> Path:
        return self.cad_dir / f"{self.name(index)}{CONFIDENCE_SUFFIX}"

    def _confidence(self, index: int) -> np.ndarray | None:
        """cad-train autolabel's per-direction confidence of the frame, while nobody saved over it;
        a sidecar of another length than the label's is ignored (with the label resampled)."""
        path = self._confidence_path(index)
        if not path.exists():
            return None
        values = np.fromfile(path, "<f4").astype(np.float64)
        return values if len(values) == self.num_directions and np.isfinite(values).all() else None

    def _free_or_other(self, depths: np.ndarray) -> np.ndarray:
        """Categories where a border has none: free at the radius, other before it."""
        return np.where(depths >= self.radius - 1e-6, FREE, OTHER).astype(np.uint8)

    def _prefilled(self, index: int) -> np.ndarray:
        if index not in self._prefills:
            if self.prefill is None:
                depths = np.full(self.num_directions, self.radius)
            else:
                history = self._history(index)
                frames = [self._scan(j) for j in history]
                out = self.prefill(frames, [self.poses[j] for j in history], self.vehicle, self.mount)
                depths = _resampled(np.asarray(out[0] if isinstance(out, tuple) else out), self.num_directions)
            self._prefills[index] = np.clip(depths.astype(np.float64), 0.0, self.radius)
        return self._prefills[index]

    def save(self, index: int, depths, categories, base: str) -> str:
        """Writes the frame's label (both files atomically) if the file on disk is still `base`;
        returns the new revision. Conflict when it is not, ValueError for a label of the wrong shape."""
        self.check_index(index)
        depths, categories = self.validate(depths, categories)
        with self._lock:
            current = self.revision(index)
            if current != base:
                raise Conflict(current)
            self.cad_dir.mkdir(exist_ok=True)
            _inside(self.cad_dir, self.sequence.path)
            write_categories(self._category_path(index), categories)
            write_depths(self._data_path(index), depths)
            self._confidence_path(index).unlink(missing_ok=True)  # a person reviewed it: no longer an auto-label
            self._record_vehicle()
            return self.revision(index)

    def unlabel(self, index: int, base: str) -> str:
        """Removes the frame's label files if they are still `base` (the frame is pre-filled again);
        returns the new revision (none). Conflict when another save came first."""
        self.check_index(index)
        with self._lock:
            current = self.revision(index)
            if current != base:
                raise Conflict(current)
            self._data_path(index).unlink(missing_ok=True)  # the depths first: without them it is unlabelled
            self._category_path(index).unlink(missing_ok=True)
            self._confidence_path(index).unlink(missing_ok=True)
            return self.revision(index)

    def _record_vehicle(self) -> None:
        """The profile the labels follow goes into cad/meta.json (where cad-train and cad-eval read it)."""
        path = self.cad_dir / "meta.json"
        meta = json.loads(path.read_text()) if path.exists() else {}
        if "vehicle" not in meta:
            write_atomic(path, json.dumps({**meta, "vehicle": self.vehicle.model_dump()}, indent=1).encode())

    def validate(self, depths, categories) -> tuple[np.ndarray, np.ndarray]:
        """Depths as real numbers (no strings, no booleans), categories as integers (no 1.9)."""
        n = self.num_directions
        if not _all_of(depths, (int, float), "fiu"):
            raise ValueError("depths and categories must be lists of numbers: depths in metres")
        if not _all_of(categories, (int,), "iu"):
            raise ValueError("depths and categories must be lists of numbers: categories as integer codes")
        depths = np.asarray(depths, dtype=np.float64)
        categories = np.asarray(categories, dtype=np.int64)
        if depths.shape != (n,) or categories.shape != (n,):
            raise ValueError(f"a label holds {n} depths and {n} categories, got {depths.shape} and {categories.shape}")
        if not np.isfinite(depths).all() or (depths < 0).any() or (depths > self.radius + 1e-6).any():
            raise ValueError(f"depths must be finite metres within 0..{self.radius:g}")
        if (categories < 0).any() or (categories >= len(CATEGORY_NAMES)).any():
            raise ValueError(f"categories must be codes 0..{len(CATEGORY_NAMES) - 1} ({', '.join(CATEGORY_NAMES)})")
        return np.minimum(depths, self.radius), categories.astype(np.uint8)

    def carry(self, index: int, depths, categories) -> dict:
        """The border of frame `index` moved into frame `index + 1` through the poses (for a start on
        the next frame); IndexError on the last frame."""
        self.check_index(index + 1)
        depths, categories = self.validate(depths, categories)
        moved = np.linalg.inv(self.poses[index + 1]) @ self.poses[index]
        new_depths, new_categories = carry_border(depths, categories, self.angles, moved, self.radius)
        return {"depths": [round(float(d), 4) for d in new_depths], "categories": [int(c) for c in new_categories]}


def _all_of(values, kinds: tuple[type, ...], dtype_kinds: str) -> bool:
    """A list or tuple whose items are all of `kinds` (bool excluded), or an array of those dtype kinds."""
    if isinstance(values, np.ndarray):  # from Python callers: whole-valued floats count as integers
        return values.dtype.kind in dtype_kinds or (
            values.dtype.kind == "f" and bool(np.all(np.isnan(values) | (values == np.round(values))))
        )
    if not isinstance(values, list | tuple):
        return False
    return all(isinstance(v, kinds) and not isinstance(v, bool) for v in values)


def carry_border(
    depths: np.ndarray, categories: np.ndarray, angles: np.ndarray, moved: np.ndarray, radius: float
) -> tuple[np.ndarray, np.ndarray]:
    """A border (one vertex per direction, in frame A) seen from frame B: `moved` maps A's sensor
    frame into B's. Neighbouring blocked vertices on one surface (a depth jump under 0.5 m or 10%)
    are joined by an edge, and a blocked vertex on no edge (a pole) is a facet across its direction,
    one direction wide; each of B's rays ends at the nearest edge or facet it crosses, with that
    vertex's category, or is free."""
    n = len(depths)
    blocked = depths < radius - 1e-6
    across = np.column_stack([-np.sin(angles), np.cos(angles)]) * (depths * np.tan(np.pi / n))[:, None]
    vertex = np.column_stack([depths * np.cos(angles), depths * np.sin(angles)])
    after = np.roll(np.arange(n), -1)
    surface = blocked & blocked[after] & (np.abs(depths[after] - depths) < np.maximum(0.5, 0.1 * depths))
    alone = blocked & ~surface & ~np.roll(surface, 1)  # a pole one direction wide: its facet
    starts = np.concatenate([vertex[alone] - across[alone], vertex[surface]])
    ends = np.concatenate([vertex[alone] + across[alone], vertex[after][surface]])
    near_cats = np.concatenate([categories[alone], categories[surface]])
    far_cats = np.concatenate([categories[alone], categories[after][surface]])
    starts, ends = starts @ moved[:2, :2].T + moved[:2, 3], ends @ moved[:2, :2].T + moved[:2, 3]
    out_depths, out_cats = np.full(n, radius), np.full(n, FREE, np.uint8)
    if not len(starts):
        return out_depths, out_cats
    # ray t * u meets segment a + s * (b - a): t = (a x v) / (u x v), s = (a x u) / (u x v)
    u = np.column_stack([np.cos(angles), np.sin(angles)])[:, None, :]
    a, v = starts[None], (ends - starts)[None]
    cross = u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (a[..., 0] * v[..., 1] - a[..., 1] * v[..., 0]) / cross
        s = (a[..., 0] * u[..., 1] - a[..., 1] * u[..., 0]) / cross
    hit = (np.abs(cross) > 1e-12) & (t > 0) & (t < radius) & (s >= -1e-9) & (s <= 1 + 1e-9)
    t = np.where(hit, t, np.inf)
    nearest = t.argmin(axis=1)
    rows = np.flatnonzero(np.isfinite(t[np.arange(n), nearest]))
    out_depths[rows] = t[rows, nearest[rows]]
    cats = np.where(s[rows, nearest[rows]] < 0.5, near_cats[nearest[rows]], far_cats[nearest[rows]])
    out_cats[rows] = np.where(cats == FREE, OTHER, cats)
    return out_depths, out_cats


def heights_over_the_way(xy: np.ndarray, height: np.ndarray) -> np.ndarray:
    """Each point's height above the ground just before it along its direction: the lowest return
    1-4 polar cells (0.25-1.0 m) nearer the sensor unless it is more than 0.3 m above the last
    ground (an object's side), else the last ground found, carried along the slope of the ground
    plane fitted to the whole scan; the first ground
    of a direction is its first cell's lowest return if that lies near the plane, else the plane.
    A slope, a road's camber or a tilted mount stays ground; a curb, a step or an object stands out
    by its height, a drop by its depth, as CAD's vehicle sees them (heights over the local ground)."""
    n, bins = WAY_DIRECTIONS, WAY_BINS
    a, distance = polar(xy, n)
    r = np.minimum((distance / WAY_STEP).astype(np.int64), bins - 1)
    lowest = np.full((n, bins), np.inf)
    np.minimum.at(lowest, (a, r), height)
    theta = ray_angles(n)
    centre = (np.arange(bins) + 0.5) * WAY_STEP
    coefficients = ground_plane(xy, height)
    plane = coefficients[0] + centre[None] * (
        coefficients[1] * np.cos(theta)[:, None] + coefficients[2] * np.sin(theta)[:, None]
    )
    ground = np.empty((n, bins))
    last = np.full(n, np.nan)  # the ground last seen in each direction, minus the plane there
    rows = np.arange(n)
    for k in range(bins):
        before = lowest[:, max(k - WAY_BEHIND, 0) : k]
        if k:
            seen = np.isfinite(before)
            nearest = np.where(seen, before, np.inf).argmin(axis=1)
            offset = before[rows, nearest] - plane[rows, max(k - WAY_BEHIND, 0) + nearest]
            # ground steps up at most a curb's height (an object's returns are not ground); down, always
            ground_like = seen.any(axis=1) & (np.isnan(last) | (offset - last < WAY_RISE))
            last = np.where(ground_like, offset, last)
        first = np.where(np.abs(lowest[:, k] - plane[:, k]) < WAY_FIRST, lowest[:, k] - plane[:, k], 0.0)
        ground[:, k] = plane[:, k] + np.where(np.isnan(last), first, last)
    return height - ground[a, r]


def _resampled(depths: np.ndarray, num_directions: int) -> np.ndarray:
    """A pre-fill on another direction grid: repeated onto a finer one, the nearest of each group
    onto a coarser one (kitti.resample_directions); other ratios cannot be mapped exactly."""
    n = len(depths)
    if n == num_directions:
        return depths
    if num_directions % n == 0:
        return np.repeat(depths, num_directions // n)
    if n % num_directions == 0:
        return resample_directions(depths, num_directions)[0]
    raise ValueError(f"the pre-fill gives {n} directions, which do not map onto {num_directions}")


def _inside(path: Path, root: Path) -> None:
    """Refuses to write through a symlink that leaves the data folder."""
    if not path.resolve().is_relative_to(root.resolve()):
        raise PermissionError(f"{path} resolves outside {root}; refusing to write there")
