"""How far the real scans' ground lies off the frame their recorded mounts give, and how a model
copes when a mount is off by that much (docs/training.md, "Recorded mounts that are off"):

    python tools/mount_error_check.py [--model M.pt ...] [--v2 data/scorecard/v2_test] [--stride 4]

Part 1, the real scans: the plane through each scan's ground returns 3-15 m out
(cad_layer.mount_check.fit_ground, as the runtime checks its mounts), in the model frame of the
mount it was recorded with (its sensor.yaml, or 1.73 m level for SemanticKITTI). A correct mount
puts that plane level at 0 m.

Part 2, with --model: benchmark v2's test split (every --stride-th frame), scored with the
sequences' own mounts and with each mount tilted or raised by the offsets a real scan shows; and
the SemanticKITTI frame's share of directions beyond the first object, as recorded (1.73 m, level)
and with its fitted plane taken into the mount.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from cad_layer.ground import Mount
from cad_layer.mount_check import fit_ground
from cad_train.evaluation.real import read_scan
from cad_train.evaluation.runner import evaluate
from cad_train.evaluation.session import dataset_selection
from cad_train.methods.registry import make_method
from cad_train.reports.real_section import KITTI, REAL
from cad_train.reports.scorecard import kitti_gates

REAL_SCANS = ("ouster_os1_128_street", "ouster_os1_32", "velodyne_vls128")
# (roll deg, pitch deg, height m) added to every recorded mount
OFFSETS = ((0.0, 0.0, 0.0), (2.0, 0.0, 0.0), (-2.0, 0.0, 0.0), (0.0, 2.0, 0.0), (0.0, -2.0, 0.0),
           (0.0, 0.0, 0.15), (0.0, 0.0, -0.15))  # fmt: skip


class OffsetMounts:
    """A method scored as if every recorded mount were off by (roll, pitch, height)."""

    def __init__(self, method, roll: float, pitch: float, height: float):
        self.method, self.change = method, (roll, pitch, height)

    def __getattr__(self, name: str):  # the name, grid, frames and description are the method's
        return getattr(self.method, name)

    def predict(self, frames, poses, vehicle, mount: Mount):
        return self.method.predict(frames, poses, vehicle, mount.moved(*self.change))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--model", action="append", default=[], help="an exported model (repeatable)")
    parser.add_argument("--v2", type=Path, default=Path("data/scorecard/v2_test"), help="benchmark v2's test split")
    parser.add_argument("--stride", type=int, default=4)
    args = parser.parse_args()
    print("| real scan | recorded mount | ground slope along x | along y | ground height |")
    print("|---|---|---|---|---|")
    scans = [(sorted((REAL / n).glob("*.bin"))[-1], None) for n in REAL_SCANS]
    scans += [(KITTI, 1.73)] if KITTI.exists() else []
    for path, height in scans:
        scan = read_scan(path, 0, height)
        fit, m = fit_ground(scan.frames[0], scan.mount), scan.mount
        print(f"| {path.parent.name} | {m.height:g} m, roll {m.roll_deg:g}, pitch {m.pitch_deg:g} | "
              f"{fit.slope_x_deg:+.2f} deg | {fit.slope_y_deg:+.2f} deg | {fit.height_m:+.3f} m |")  # fmt: skip
    if not args.model:
        return
    selection = dataset_selection(args.v2, "test", None, args.stride)
    print("\n| model | " + " | ".join(f"roll {r:+g}, pitch {p:+g}, height {h:+g} m" for r, p, h in OFFSETS) + " |")
    print("|---|" + "---|" * len(OFFSETS))
    kitti_rows = []
    for spec in args.model:
        method = make_method(spec)
        cells = []
        for change in OFFSETS:
            scores = evaluate(OffsetMounts(method, *change), selection).scores
            cells.append(f"{100 * scores['total_accuracy']:.1f}% / {100 * scores['observable_accuracy']:.1f}%")
        print(f"| {method.name} (v2 test: all / observable) | " + " | ".join(cells) + " |")
        if KITTI.exists():
            as_recorded = kitti_gates(method)["kitti_beyond"]
            scan = read_scan(KITTI, method.num_frames - 1, 1.73)
            fixed = kitti_gates(OffsetMounts(method, *fit_ground(scan.frames[0], scan.mount).correction()))
            kitti_rows.append(f"| {method.name} | {as_recorded:.1f}% | {fixed['kitti_beyond']:.1f}% |")
    if kitti_rows:
        print("\n| model | SemanticKITTI beyond the first object: recorded mount | levelled by its ground plane |")
        print("|---|---|---|")
        print("\n".join(kitti_rows))


if __name__ == "__main__":
    main()
