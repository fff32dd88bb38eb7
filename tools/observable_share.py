"""Per category, how many of a labelled sequence's borders are observable from its frames
(cad_train.data.observability): the ceiling of every method on it, by what blocks.

    build/venv/bin/python tools/observable_share.py out/v2_test/sequences/test_street_vls128 [...]
"""

from __future__ import annotations

import argparse

import numpy as np

from cad_train.data.kitti import find_sequences
from cad_train.data.labels import CATEGORY_NAMES
from cad_train.data.observability import observable_directions
from cad_train.evaluation.runner import OBSERVABLE_HISTORY


def shares(folder: str, radius: float) -> dict[str, tuple[int, float]]:
    """{category: (directions, observable share)} over every labelled frame of one sequence."""
    (sequence,) = find_sequences(folder)
    counts = np.zeros((len(CATEGORY_NAMES), 2), np.int64)
    for i in range(len(sequence)):
        if not sequence.has_label(i):
            continue
        window = [max(i - k, 0) for k in range(OBSERVABLE_HISTORY + 1)]
        depths, categories = np.minimum(sequence.depths(i), radius), sequence.categories(i)
        if categories is None:
            categories = np.zeros(len(depths), np.uint8)
        seen = observable_directions(
            [sequence.scan(j) for j in window], [sequence.poses[j] for j in window], depths, radius,
            sequence.model_frame,
        )  # fmt: skip
        for code in range(len(CATEGORY_NAMES)):
            counts[code] += ((categories == code).sum(), ((categories == code) & seen).sum())
    return {name: (int(n), k / n) for name, (n, k) in zip(CATEGORY_NAMES, counts, strict=True) if n}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("sequences", nargs="+")
    parser.add_argument("--radius", type=float, default=15.0)
    args = parser.parse_args()
    for folder in args.sequences:
        cells = ", ".join(
            f"{name} {n} ({100 * share:.0f}% observable)" for name, (n, share) in shares(folder, args.radius).items()
        )
        print(f"{folder}: {cells}")


if __name__ == "__main__":
    main()
