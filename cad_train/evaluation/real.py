"""cad-eval real: models and baselines on real scans, the check a synthetic score cannot replace.

A scan is a KITTI-style `.bin` (float32 x y z intensity, sensor frame). Its folder may hold
`sensor.yaml` (sensor_height, optional roll_deg / pitch_deg) and `poses.txt` (history frames, KITTI
format, lidar of frame 0 -> lidar of frame i). CAD labels drawn with cad-label (`cad/<scan>.data`),
or a SemanticKITTI `.label` beside the scan (the car profile's road-border semantics,
cad_train.data.semantickitti), give an accuracy.
Reported per scan: the share of directions blocked within 2 m (on an open street a robot must be
free to move) and, with labels, the accuracy; a top view with every method's border.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from cad_layer import GridSpec
from cad_layer.ground import Mount, crop_ego_body
from cad_layer.outputs import ray_angles
from cad_train.common.profiles import CAR
from cad_train.data.kitti import SENSOR_FILE, read_mount_file, read_poses, resample_directions, resolve_mount
from cad_train.data.labels import read_depths
from cad_train.data.semantickitti import frame_labels

BLOCKED_WITHIN = 2.0  # m
# The baselines' grid on real scans when no model gives one (the shipped model's 192 directions).
REAL_GRID = GridSpec(radius=15.0, num_directions=192)


@dataclass(frozen=True)
class RealScan:
    name: str
    frames: list[np.ndarray]  # current first, then history
    poses: list[np.ndarray]
    mount: Mount
    labels: np.ndarray | None  # CAD depths per direction (R = 15 m, 384 directions), when labelled

    @property
    def model_frame(self) -> np.ndarray:
        return self.mount.model_frame()


def read_scan(path: Path, num_history: int = 4, sensor_height: float | None = None) -> RealScan:
    """The scan with the frames before it (by poses.txt order) and its labels when a .label is beside it."""
    if not path.is_file():
        raise FileNotFoundError(f"no scan at {path}")
    raw = np.fromfile(path, "<f4")
    if raw.size == 0 or raw.size % 4:
        raise ValueError(f"{path}: not a float32 N x 4 scan ({raw.size} values)")
    scans = sorted(path.parent.glob("*.bin"))
    index = scans.index(path)
    frames, poses = [raw.reshape(-1, 4)], [np.eye(4)]
    if (path.parent / "poses.txt").exists():
        all_poses = read_poses(path.parent)
        if len(all_poses) != len(scans):
            raise ValueError(f"{path.parent}: {len(scans)} scans but {len(all_poses)} poses")
        history = [max(index - k, 0) for k in range(num_history + 1)]
        frames = [np.fromfile(scans[i], "<f4").reshape(-1, 4) for i in history]
        poses = [all_poses[i] for i in history]
    labels = None
    label_path = path.with_suffix(".label")
    cad_label = path.parent / "cad" / f"{path.stem}.data"
    if cad_label.exists():  # drawn with cad-label (tests/data/real/ouster_os1_128_street)
        labels = read_depths(cad_label, GridSpec().num_directions)
    elif label_path.exists():
        classes = (np.fromfile(label_path, "<u4") & 0xFFFF).astype(np.int64)
        if len(classes) != len(frames[0]):
            raise ValueError(f"{label_path}: {len(classes)} labels for {len(frames[0])} points")
        labels, _ = frame_labels(frames[0][:, :3].astype(np.float64), classes, classes >= 252, GridSpec(), CAR)
    name = f"{path.parent.name}_{path.stem}"
    from_file = read_mount_file(path.parent)
    mount = resolve_mount({SENSOR_FILE: from_file} if from_file else {}, sensor_height, path.parent)
    return RealScan(name, frames, poses, mount, labels)


def crop_scan(scan: RealScan, ego_box: tuple[float, float, float, float] | None) -> RealScan:
    """The scan without its vehicle's own returns (cad_layer.ground.crop_ego_body), for every method."""
    if ego_box is None:
        return scan
    return replace(scan, frames=[crop_ego_body(f, ego_box) for f in scan.frames])


def score_scan(method, scan: RealScan) -> dict:
    depths, _ = method.predict(scan.frames, scan.poses, CAR, scan.mount)
    row = {"blocked_2m": float((depths < BLOCKED_WITHIN).mean()), "depths": depths}
    if scan.labels is not None:
        truth, _ = resample_directions(scan.labels, len(depths))
        row["accuracy"] = float((np.abs(depths - np.minimum(truth, method.radius)) <= 0.5).mean())
    return row


def top_view(scan: RealScan, rows: dict[str, dict], out: Path, radius: float = 15.0) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    p = scan.frames[0]
    height = (np.c_[p[:, :3], np.ones(len(p))] @ scan.model_frame.T)[:, 2]
    near = np.hypot(p[:, 0], p[:, 1]) < radius + 3
    fig, ax = plt.subplots(figsize=(6.4, 6.4))
    ax.scatter(p[near, 0], p[near, 1], c=np.clip(height[near], -0.5, 2.5), s=0.3, cmap="viridis")
    if scan.labels is not None:
        _border(ax, scan.labels, "k", "labels", 2.5)
    for k, (name, row) in enumerate(rows.items()):
        _border(ax, row["depths"], f"C{k + 1}", f"{name}: {100 * row['blocked_2m']:.0f}% blocked < 2 m", 1.5)
    ax.add_patch(plt.Circle((0, 0), BLOCKED_WITHIN, fill=False, ls=":", color="grey"))
    ax.set_aspect("equal")
    ax.set_xlim(-radius - 1, radius + 1)
    ax.set_ylim(-radius - 1, radius + 1)
    ax.set_title(f"{scan.name} (sensor {scan.mount.height:.2f} m above the ground)", fontsize=9)
    ax.legend(fontsize=7, loc="lower left")
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return out


def _border(ax, depths: np.ndarray, colour: str, label: str, width: float) -> None:
    closed = np.r_[: len(depths), 0]  # back to the first ray
    angles = ray_angles(len(depths))[closed]
    ax.plot(depths[closed] * np.cos(angles), depths[closed] * np.sin(angles), color=colour, lw=width, label=label)
