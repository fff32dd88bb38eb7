#!/usr/bin/env python3
"""How well `cad-train autolabel --poses auto` tells drifting poses (docs/autolabel.md, "Drifting tf"):
for cad-sim recordings, the alignment error (cad_train.label.pose_check) on the true poses, on
KISS-ICP's, and on the true poses with a heading that drifts about the first pose and a travel
that is too long; and which the labeller would take.

    python tools/pose_drift_check.py [--frames 40]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from cad_train.data.kitti import Sequence  # noqa: E402
from cad_train.label.odometry import recording_odometry  # noqa: E402
from cad_train.label.pose_check import alignment_errors, drifted, holds_better  # noqa: E402
from cad_train.sim.generate import SequenceConfig, generate_sequence  # noqa: E402

RECORDINGS = (
    ("street", "vlp16", 3),
    ("park", "os1-64", 4),
    ("parking_lot", "vlp16", 5),
    ("indoor_corridor", "os1-64", 3),
)
DRIFTS = ((0.05, 1.02), (0.3, 1.05))  # degrees of heading a frame, travel scale


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--frames", type=int, default=40)
    args = parser.parse_args()
    header = " | ".join(f"drifting {d:g} deg a frame, {100 * (s - 1):.0f}%" for d, s in DRIFTS)
    print(f"| recording | true poses | KISS-ICP's | {header} |")
    print("|---|---|---|" + "---|" * len(DRIFTS))
    with tempfile.TemporaryDirectory() as tmp:
        for family, sensor, seed in RECORDINGS:
            config = SequenceConfig(scenario=family, seed=seed, frames=args.frames, sensor=sensor, sequence="s")
            recording = Sequence(generate_sequence(config, Path(tmp) / f"{family}_{sensor}"))
            kiss = recording_odometry(recording.scan, len(recording), recording.mount).poses
            drifting = [drifted(recording.poses, d, s) for d, s in DRIFTS]
            true, other, *own = alignment_errors(recording.scan, [recording.poses, kiss, *drifting], recording.mount)
            cells = [f"{e:.3f} m ({'KISS-ICP taken' if holds_better(e, other) else 'kept'})" for e in own]
            taken = "KISS-ICP taken" if holds_better(true, other) else "kept"
            print(f"| {sensor} {family} (seed {seed}) | {true:.3f} m ({taken}) | {other:.3f} m | {' | '.join(cells)} |",
                  flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
