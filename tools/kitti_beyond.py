"""What a model's border runs into where it lies beyond the first physical object on the
SemanticKITTI sample (the scorecard's gate, cad_train.reports.scorecard.kitti_gates): per such
direction, the class of the first object's returns, their heights above the local ground, and the
classes between it and the border. docs/training.md, stop 53.

    python tools/kitti_beyond.py MODEL.pt [MODEL.pt ...]
"""

import argparse
from collections import Counter
from pathlib import Path

import numpy as np

from cad_layer import GridSpec
from cad_layer.outputs import polar
from cad_train.common.profiles import CAR
from cad_train.data.semantickitti import DRIVABLE, PHYSICAL, first_objects, local_ground
from cad_train.evaluation.real import read_scan, score_scan
from cad_train.methods.registry import CADMethod
from cad_train.reports.real_section import KITTI

NAMES = {
    10: "car", 11: "bicycle", 13: "bus", 15: "motorcycle", 16: "on-rails", 18: "truck", 20: "other-vehicle",
    30: "person", 31: "bicyclist", 32: "motorcyclist", 40: "road", 44: "parking", 48: "sidewalk",
    49: "other-ground", 50: "building", 51: "fence", 52: "other-structure", 60: "lane-marking",
    70: "vegetation", 71: "trunk", 72: "terrain", 80: "pole", 81: "sign", 99: "other-object",
}  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("models", nargs="+", type=Path)
    parser.add_argument("--scan", type=Path, default=KITTI, help="a SemanticKITTI .bin with its .label beside it")
    args = parser.parse_args()
    if not args.scan.exists():
        raise SystemExit(f"{args.scan}: no such scan (the SemanticKITTI sample lives in ../shared/data)")
    classes = (np.fromfile(args.scan.with_suffix(".label"), "<u4") & 0xFFFF).astype(np.int64)
    vehicle = CAR.with_sensor_height(1.73)
    for path in args.models:
        method = CADMethod(path)
        scan = read_scan(args.scan, method.num_frames - 1, 1.73)
        depths = score_scan(method, scan)["depths"]
        points = scan.frames[0][:, :3].astype(np.float64)
        grid = GridSpec(radius=method.radius, num_radial=8, num_directions=len(depths))
        first, _ = first_objects(points, classes, grid, vehicle)
        height = points[:, 2] - local_ground(points, np.isin(classes, DRIVABLE), -vehicle.sensor_height)
        index, ranges = polar(points, len(depths))
        physical = np.isin(classes, PHYSICAL) | (classes >= 252)
        ahead = first < method.radius
        beyond = np.flatnonzero((depths > first + 0.5) & ahead)
        print(f"{path.name}: {len(beyond)} of {int(ahead.sum())} directions beyond the first object")
        between = Counter()
        for k in beyond:
            way = (index == k) & (ranges > first[k]) & (ranges < depths[k])
            between.update(NAMES.get(int(c), str(c)) for c in classes[way])
            at_first = (index == k) & (np.abs(ranges - first[k]) < 0.05) & physical
            hit = (way & physical) | at_first
            kind = Counter(NAMES.get(int(c), str(c)) for c in classes[at_first])
            h = np.percentile(height[hit], [10, 50, 90]) if hit.any() else [np.nan] * 3
            band = int((hit & (height > vehicle.step_height) & (height < vehicle.vehicle_height)).sum())
            print(f"  direction {k}: first object {first[k]:.1f} m ({', '.join(kind)}), border {depths[k]:.1f} m; "
                  f"{int(hit.sum())} physical returns up to the border, heights {h[0]:.2f} / {h[1]:.2f} / {h[2]:.2f} m "
                  f"(10th / 50th / 90th percentile), {band} in the car's band")  # fmt: skip
        print(f"  between the first objects and the borders: {dict(between.most_common(6))}")


if __name__ == "__main__":
    main()
