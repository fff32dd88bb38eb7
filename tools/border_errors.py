"""Which way a model's border errs on a sequence: on the observable directions, the share within 0.5 m
of the truth, beyond it (long) and before it (short), for free directions and the others, from the
predictions `cad-eval dataset --save-predictions` wrote.

    cad-eval dataset SEQ --method a.pt --method b.pt --save-predictions PRED
    python tools/border_errors.py SEQ PRED/a PRED/b

The scores say how often a model is right; this says whether it misses by running on or by stopping
early, which the VLS-128 street's gate needs (docs/training.md, stop 54)."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from cad_train.data.kitti import Sequence
from cad_train.data.labels import read_depths
from cad_train.data.metrics import CORRECT_WITHIN
from cad_train.data.observability import observable_directions
from cad_train.evaluation.runner import OBSERVABLE_HISTORY

RADIUS = 15.0  # m, the paper grid's: a free direction's truth


def observable_per_frame(sequence: Sequence, history: int = OBSERVABLE_HISTORY) -> list[np.ndarray]:
    """Each frame's observable directions, with the history the models get (the first frame repeated)."""
    flags = []
    for i in range(len(sequence)):
        frames = [max(i - k, 0) for k in range(history + 1)]
        scans, poses = [sequence.scan(j) for j in frames], [sequence.poses[j] for j in frames]
        flags.append(observable_directions(scans, poses, sequence.depths(i), RADIUS, sequence.model_frame))
    return flags


def split(predicted: np.ndarray, truth: np.ndarray) -> tuple[float, float, float]:
    """(right, long, short) shares."""
    error = predicted - truth
    within = CORRECT_WITHIN
    return tuple(float(m.mean()) for m in (np.abs(error) <= within, error > within, error < -within))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("sequence", type=Path, help="one KITTI-layout sequence folder with cad/ labels")
    parser.add_argument("predictions", type=Path, nargs="+", help="folders of <frame>.data predictions")
    args = parser.parse_args()
    sequence = Sequence(args.sequence)
    observable = observable_per_frame(sequence)
    truth = np.minimum(np.concatenate([sequence.depths(i) for i in range(len(sequence))]), RADIUS)  # as cad-eval
    flags = np.concatenate(observable)
    free = truth >= RADIUS - 0.1
    print(f"{len(sequence)} frames, {flags.sum()} observable directions ({(flags & free).sum()} free)")
    print("| predictions | free: right / long / short | others: right / long / short |")
    print("|---|---|---|")
    for folder in args.predictions:
        names = [sequence.scans[i].stem for i in range(len(sequence))]
        folder = folder / sequence.path.name if (folder / sequence.path.name).is_dir() else folder
        missing = [n for n in names if not (folder / f"{n}.data").exists()]
        if missing:
            raise SystemExit(f"{folder}: no prediction for frame {missing[0]} ({len(missing)} missing)")
        predicted = np.concatenate([read_depths(folder / f"{n}.data", len(sequence.depths(0))) for n in names])
        cells = [split(predicted[flags & kind], truth[flags & kind]) for kind in (free, ~free)]
        row = " | ".join(" / ".join(f"{100 * v:.0f}%" for v in c) for c in cells)
        print(f"| {folder} | {row} |")


if __name__ == "__main__":
    main()
