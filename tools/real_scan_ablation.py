"""What makes a model block on real scans: the same real scan changed in one respect at a time.

    build/venv/bin/python tools/real_scan_ablation.py [MODEL] [--kitti ../shared/data/semantickitti_sample/000000.bin]

Variants: the scan as given; the mount height moved to the UGV's 0.8 m (z shifted, the height
passed along); intensities constant, x255 or zero; a quarter of the points; every other ring
(the scan's own rings); no points within 2.5 m. Printed per scan: the share of
directions blocked within 2 m, the median depth and, for the labelled SemanticKITTI scan, the
accuracy. Works with models that take `sensor_height` (ground frame) and with older ones that
do not (sensor frame), so the same script measured the model before the ground frame.
"""

from __future__ import annotations

import argparse
import inspect
from pathlib import Path

import numpy as np

from cad_layer import GridSpec
from cad_layer.model import SHIPPED_MODEL, CADModel
from cad_layer.outputs import polar
from cad_train.common.profiles import CAR
from cad_train.data.semantickitti import frame_labels

REAL = Path(__file__).resolve().parents[1] / "tests" / "data" / "real"
SCANS = {
    "OS1-128 street": ("ouster_os1_128_street/000000.bin", 2.1),
    "OS1-32 street": ("ouster_os1_32/000000.bin", 2.1),
    "VLS-128 road": ("velodyne_vls128/000000.bin", 2.0),
}


def rings(points: np.ndarray) -> np.ndarray:
    """Each point's ring: drivers that store a ring after the other (KITTI, Ouster here) wrap in
    azimuth once per ring; otherwise (column order, VLS-128 here) rings are the elevation bands."""
    azimuth = np.arctan2(points[:, 1], points[:, 0])
    for wraps in (np.diff(azimuth) < -np.pi, np.diff(azimuth) > np.pi):
        if 16 <= wraps.sum() <= 200:
            return np.concatenate([[0], np.cumsum(wraps)])
    elevation = np.degrees(np.arctan2(points[:, 2], np.hypot(points[:, 0], points[:, 1])))
    order = np.sort(elevation)
    return np.searchsorted(order[np.flatnonzero(np.diff(order) > 0.05)], elevation)


def every_other_ring(points: np.ndarray) -> np.ndarray:
    return points[rings(points) % 2 == 0]


def variants(points: np.ndarray, height: float):
    yield "as given", points, height
    low = points.copy()
    low[:, 2] += height - 0.8
    yield "mount moved to 0.8 m", low, 0.8
    for name, scale in (("intensity constant 0.3", None), ("intensity x255", 255.0), ("intensity zero", 0.0)):
        changed = points.copy()
        changed[:, 3] = 0.3 if scale is None else changed[:, 3] * scale
        yield name, changed, height
    yield "a quarter of the points", points[np.random.default_rng(0).random(len(points)) < 0.25], height
    yield "every other ring", every_other_ring(points), height
    yield "no points within 2.5 m", points[np.hypot(points[:, 0], points[:, 1]) > 2.5], height


def border_steps(points: np.ndarray, classes: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """Height rise (m) at each labelled road -> sidewalk/terrain border: median z of the sidewalk or
    terrain points within 1 m beyond it minus that of the road points within 1 m before it."""
    j, r = polar(points, len(labels))
    road, border = np.isin(classes, (40, 44, 49, 60)), np.isin(classes, (48, 72))
    rises = []
    for k in np.flatnonzero(labels < 15.0):
        ray = j == k
        before = ray & road & (r > labels[k] - 1.0) & (r < labels[k] - 0.1)
        after = ray & border & (r > labels[k]) & (r < labels[k] + 1.0)
        if before.sum() > 2 and after.sum() > 2:
            rises.append(np.median(points[after, 2]) - np.median(points[before, 2]))
    return np.asarray(rises)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("model", nargs="?", default=str(SHIPPED_MODEL))
    parser.add_argument("--kitti", type=Path, help="the labelled SemanticKITTI scan (HDL-64E at 1.73 m)")
    args = parser.parse_args()
    model = CADModel.load(args.model)
    takes_height = "sensor_height" in inspect.signature(model.infer).parameters
    scans = {name: (REAL / rel, h) for name, (rel, h) in SCANS.items()}
    if args.kitti:
        scans["SemanticKITTI HDL-64E"] = (args.kitti, 1.73)
    print("| scan | variant | blocked within 2 m | median depth (m) | accuracy |\n|---|---|---|---|---|")
    for name, (path, height) in scans.items():
        points = np.fromfile(path, "<f4").reshape(-1, 4).copy()
        labels = None
        if path.with_suffix(".label").exists():
            classes = (np.fromfile(path.with_suffix(".label"), "<u4") & 0xFFFF).astype(np.int64)
            labels, _ = frame_labels(points[:, :3].astype(np.float64), classes, classes >= 252,
                                     GridSpec(num_directions=model.grid.num_directions), CAR)  # fmt: skip
        for variant, changed, h in variants(points, height):
            depths, _ = model.infer([changed], [np.eye(4)], **({"sensor_height": h} if takes_height else {}))
            accuracy = f"{100 * (np.abs(depths - labels) <= 0.5).mean():.1f}%" if labels is not None else "-"
            print(f"| {name} | {variant} | {100 * (depths < 2).mean():.1f}% | {np.median(depths):.2f} | {accuracy} |")
        if labels is not None:
            rises = border_steps(points, classes, labels)
            shares = ", ".join(
                f"{100 * (np.abs(rises) < t).mean():.0f}% below {100 * t:.0f} cm" for t in (0.03, 0.05, 0.08)
            )
            print(f"\n{name}: {len(rises)} labelled road -> sidewalk/terrain borders with points on both sides; "
                  f"height rise median {100 * np.median(rises):.1f} cm; {shares}")  # fmt: skip


if __name__ == "__main__":
    main()
