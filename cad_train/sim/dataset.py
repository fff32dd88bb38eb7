"""The KITTI / SemanticKITTI odometry layout of design.md, plus the CAD labels and their sidecar.

sequences/<seq>/velodyne/<frame>.bin     float32 x y z intensity (sensor frame)
sequences/<seq>/labels/<frame>.label     uint32 SemanticKITTI: class | instance << 16
sequences/<seq>/poses.txt                sensor -> odom, 3x4 row-major per line (calib Tr = I)
sequences/<seq>/calib.txt, times.txt
sequences/<seq>/cad/<frame>.data         float64 accessible depth per direction (m)
sequences/<seq>/cad/<frame>.category     uint8 per direction: cad_train.data.labels.CATEGORY_NAMES
sequences/<seq>/cad/<frame>.object       uint32 per point: object id, 0 for the ground
sequences/<seq>/cad/meta.json            grid, vehicle, sensor, scenario, seed, object table
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from cad_train.data.labels import write_atomic, write_categories, write_depths

CALIB = (
    "".join(f"P{k}: 7.0e+02 0 6.0e+02 0 0 7.0e+02 1.8e+02 0 0 0 1 0\n" for k in range(4))
    + "Tr: 1 0 0 0 0 1 0 0 0 0 1 0\n"
)


class SequenceWriter:
    """Writes one sequence frame by frame; finish() writes poses, times and meta.json."""

    def __init__(self, root: str | Path, sequence: str = "00"):
        self.dir = Path(root) / "sequences" / sequence
        for sub in ("velodyne", "labels", "cad"):
            (self.dir / sub).mkdir(parents=True, exist_ok=True)
        self.poses: list[np.ndarray] = []
        self.times: list[float] = []

    def add(
        self,
        index: int,
        t: float,
        pose: np.ndarray,
        points: np.ndarray,
        label: np.ndarray,
        object_id: np.ndarray,
        depths: np.ndarray,
        category: np.ndarray,
    ) -> None:
        name = f"{index:06d}"
        points.astype("<f4").tofile(self.dir / "velodyne" / f"{name}.bin")
        label.astype("<u4").tofile(self.dir / "labels" / f"{name}.label")
        object_id.astype("<u4").tofile(self.dir / "cad" / f"{name}.object")
        write_categories(self.dir / "cad" / f"{name}.category", category)
        write_depths(self.dir / "cad" / f"{name}.data", depths)
        self.poses.append(pose)
        self.times.append(t)

    def finish(self, meta: dict) -> Path:
        with open(self.dir / "poses.txt", "w") as f:
            for pose in self.poses:
                f.write(" ".join(f"{v:.9e}" for v in pose[:3].reshape(-1)) + "\n")
        (self.dir / "times.txt").write_text("".join(f"{t:.6e}\n" for t in self.times))
        (self.dir / "calib.txt").write_text(CALIB)
        # written last and whole: a sequence with a meta.json is complete (cad-sim benchmark resumes on it)
        write_atomic(self.dir / "cad" / "meta.json", (json.dumps(meta, indent=1, sort_keys=True) + "\n").encode())
        return self.dir
