"""What makes a model block on real scans: the same real scan changed in one respect at a time.

    build/venv/bin/python tools/real_scan_ablation.py [MODEL] [--kitti ../shared/data/semantickitti_sample/000000.bin]

Variants: the scan as given; the mount height moved to the UGV's 0.8 m (z shifted, the height
passed along); intensities constant, x255 or zero; a quarter of the points; every other ring
(elevation bands of the scan itself); no points within 2.5 m. Printed per scan: the share of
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
from cad_layer.profiles import CAR
from cad_train.semantickitti import frame_labels

REAL = Path(__file__).resolve().parents[1] / "tests" / "data" / "real"
SCANS = {
    "OS1-128 street": ("ouster_os1_128_street/000000.bin", 2.1),
    "OS1-32 street": ("ouster_os1_32/000000.bin", 2.1),
    "VLS-128 road": ("velodyne_vls128/000000.bin", 2.0),
}


def every_other_ring(points: np.ndarray) -> np.ndarray:
    elevation = np.degrees(np.arctan2(points[:, 2], np.hypot(points[:, 0], points[:, 1])))
    order = np.sort(elevation)
    edges = order[np.flatnonzero(np.diff(order) > 0.05)]  # gaps between the scan's rings
    ring = np.searchsorted(edges, elevation)
    return points[ring % 2 == 0]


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


if __name__ == "__main__":
    main()
