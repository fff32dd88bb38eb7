"""Reading the KITTI / SemanticKITTI odometry layout of design.md: scans, poses, CAD labels."""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from cad_layer.ground import Mount
from cad_train.common.profiles import UGV, VehicleProfile
from cad_train.data.labels import CONFIDENCE_SUFFIX, read_categories, read_confidence, read_depths

# Beside poses.txt in a KITTI-layout sequence: `sensor_height: 1.73` (m of the LiDAR above the
# ground), optionally `roll_deg` and `pitch_deg` of the mount.
SENSOR_FILE = "sensor.yaml"
HEIGHT_TOLERANCE = 0.01  # m; two sources of one sequence's height may differ by rounding only


def read_calib_tr(path: Path) -> np.ndarray:
    """Tr (velodyne -> camera 0) from calib.txt; identity when the file or the entry is missing."""
    tr = np.eye(4)
    if path.exists():
        for line in path.read_text().splitlines():
            if line.startswith("Tr:"):
                values = [float(v) for v in line.split()[1:]]
                if len(values) != 12:
                    raise ValueError(f"{path}: Tr needs 12 numbers, got {len(values)}")
                tr[:3] = np.reshape(values, (3, 4))
    return tr


def read_poses(sequence: Path) -> np.ndarray:
    """Velodyne -> odom poses (N, 4, 4) from poses.txt (camera poses) and calib.txt's Tr."""
    path = sequence / "poses.txt"
    if not path.exists():
        raise FileNotFoundError(f"{sequence}: no poses.txt (history frames need poses)")
    rows = np.loadtxt(path, ndmin=2)
    if rows.shape[1] != 12:
        raise ValueError(f"{path}: each line needs 12 numbers (a 3x4 pose), got {rows.shape[1]}")
    poses = np.tile(np.eye(4), (len(rows), 1, 1))
    poses[:, :3] = rows.reshape(-1, 3, 4)
    tr = read_calib_tr(sequence / "calib.txt")
    return np.linalg.inv(tr) @ poses @ tr


def read_mount_file(folder: Path) -> Mount | None:
    """The folder's sensor.yaml (sensor_height, optional roll_deg and pitch_deg), None when absent."""
    path = folder / SENSOR_FILE
    return Mount.from_yaml(path) if path.exists() else None


def resolve_mount(sources: dict[str, Mount], override: float | None, where: Path) -> Mount:
    """One mount from the sources that give one (name -> mount), or the override's height."""
    heights = {name: m.height for name, m in sources.items()}
    if len(heights) == 2 and abs(np.subtract(*heights.values())) > HEIGHT_TOLERANCE:
        raise ValueError(f"{where}: contradicting sensor heights {heights}; fix one or pass --sensor-height")
    mount = next(iter(sources.values()), None)
    if override is not None:
        return (mount or Mount(override, source="--sensor-height")).with_height(override, "--sensor-height")
    if mount is None:
        raise ValueError(
            f"{where}: no sensor height known: write {SENSOR_FILE} beside the scans (sensor_height: <m>) "
            "or pass --sensor-height"
        )
    return mount


@dataclass(frozen=True)
class Sequence:
    """One sequence folder: sequences/<name>/ with velodyne/ (or the scans in it), poses.txt (optional
    for a single scan) and optionally cad/.

    `sensor_height` (m) overrides the height the sequence's metadata gives (cad-eval --sensor-height)."""

    path: Path
    sensor_height: float | None = None

    @property
    def name(self) -> str:
        return self.path.name

    @cached_property
    def scans(self) -> list[Path]:
        """velodyne/*.bin, or *.bin in the folder itself (a flat folder of real scans, tests/data/real)."""
        folder = self.path / "velodyne" if (self.path / "velodyne").is_dir() else self.path
        scans = sorted(folder.glob("*.bin"))
        if not scans:
            raise FileNotFoundError(f"{self.path}: no velodyne/*.bin scans")
        return scans

    @cached_property
    def poses(self) -> np.ndarray:
        if len(self.scans) == 1 and not (self.path / "poses.txt").exists():
            return np.eye(4)[None]  # one scan needs no poses: it has no history
        poses = read_poses(self.path)
        if len(poses) != len(self.scans):
            raise ValueError(f"{self.path}: {len(self.scans)} scans but {len(poses)} poses")
        return poses

    @cached_property
    def meta(self) -> dict:
        path = self.path / "cad" / "meta.json"
        return json.loads(path.read_text()) if path.exists() else {}

    @cached_property
    def mount(self) -> Mount:
        """sensor_height, roll_deg, pitch_deg of the LiDAR over the ground, from sensor.yaml or cad-sim's
        meta.json (both may be present if they agree), or the override; ValueError when none is known."""
        sources = {}
        from_file = read_mount_file(self.path)
        if from_file is not None:
            sources[str(self.path / SENSOR_FILE)] = from_file
        meta_mount = self.meta.get("mount")
        if meta_mount is None and self.meta.get("format") == "cad-sim/1" and "vehicle" in self.meta:
            meta_mount = {"sensor_height": self.meta["vehicle"]["sensor_height"]}  # v1 sets: level mounts
        if meta_mount:
            where = str(self.path / "cad" / "meta.json")
            sources[where] = Mount.from_mapping(meta_mount, where)
        return resolve_mount(sources, self.sensor_height, self.path)

    @cached_property
    def model_frame(self) -> np.ndarray:
        """Sensor -> ground frame of this sequence's LiDAR (cad_layer.ground)."""
        return self.mount.model_frame()

    def __len__(self) -> int:
        return len(self.scans)

    def scan(self, index: int) -> np.ndarray:
        raw = np.fromfile(self.scans[index], dtype="<f4")
        if raw.size % 4:
            raise ValueError(f"{self.scans[index]}: size is not a multiple of 4 float32 values")
        return raw.reshape(-1, 4)

    def label_path(self, index: int) -> Path:
        return self.path / "cad" / f"{self.scans[index].stem}.data"

    def has_label(self, index: int) -> bool:
        return self.label_path(index).exists()

    def depths(self, index: int) -> np.ndarray:
        return read_depths(self.label_path(index))

    def categories(self, index: int) -> np.ndarray | None:
        path = self.path / "cad" / f"{self.scans[index].stem}.category"
        return read_categories(path) if path.exists() else None

    def confidence(self, index: int) -> np.ndarray | None:
        """An auto-label's per-direction confidence (cad-train autolabel), None for a hand or exact label."""
        path = self.path / "cad" / f"{self.scans[index].stem}{CONFIDENCE_SUFFIX}"
        return read_confidence(path) if path.exists() else None


def find_sequences(root: str | Path, sensor_height: float | None = None) -> list[Sequence]:
    """A dataset root (with sequences/), or one sequence folder."""
    root = Path(root)
    if sensor_height is not None:
        Mount(sensor_height, source="--sensor-height")  # refuses a bad height before any folder is read
    if (root / "velodyne").is_dir() or any(root.glob("*.bin")):
        return [Sequence(root, sensor_height)]
    folders = sorted(p for p in (root / "sequences").glob("*") if (p / "velodyne").is_dir())
    if not folders:
        raise FileNotFoundError(f"{root}: no sequences/<name>/velodyne folders (KITTI layout)")
    return [Sequence(p, sensor_height) for p in folders]


def resample_directions(values: np.ndarray, num_directions: int, categories: np.ndarray | None = None):
    """Labels of N directions at a grid of N / k: the nearest border among each group of k rays
    (and its category). Ray j of the coarse grid is centred between fine rays k j .. k j + k - 1."""
    n = len(values)
    if n == num_directions:
        return values, categories
    if n % num_directions:
        raise ValueError(f"labels with {n} directions cannot be resampled to {num_directions}")
    groups = values.reshape(num_directions, n // num_directions)
    nearest = groups.argmin(axis=1)
    rows = np.arange(num_directions)
    cats = None if categories is None else categories.reshape(num_directions, -1)[rows, nearest]
    return groups[rows, nearest], cats


def resample_confidence(values: np.ndarray, num_directions: int) -> np.ndarray:
    """Confidences of N directions at a grid of N / k: the least sure of each group of k rays."""
    n = len(values)
    if n % num_directions:
        raise ValueError(f"confidences of {n} directions cannot be resampled to {num_directions}")
    return values.reshape(num_directions, n // num_directions).min(axis=1)


def sequence_vehicle(sequence: Sequence, default: VehicleProfile = UGV) -> VehicleProfile:
    vehicle = sequence.meta.get("vehicle")
    return VehicleProfile(**vehicle) if vehicle else default
