"""Where does a model lose a drop as the robot closes in? The stair hall of `cad-nav`, the robot
facing the stairwell from 7 m down to 1 m (cad_train/nav/blind_zone.py): the model's border in the
forward directions against the exact ground truth, and the share of them within 0.5 m.

    build/venv/bin/python tools/nav_blind_zone.py [MODEL.pt]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from cad_layer.model import SHIPPED_MODEL, CADModel
from cad_train.nav.blind_zone import FORWARD_DEG, blind_zone_rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("model", nargs="?", type=Path, default=SHIPPED_MODEL)
    args = parser.parse_args()
    model = CADModel.load(args.model)
    print(f"{args.model.name}: forward directions (|phi| < {FORWARD_DEG:.0f} deg) facing the stairwell")
    print("| distance to the edge (m) | truth, median (m) | model, median (m) | within 0.5 m | model's confidence |")
    print("|---|---|---|---|---|")
    for row in blind_zone_rows(model):
        print(f"| {row.distance:.0f} | {row.truth_median:.1f} | {row.model_median:.1f} "
              f"| {100 * row.within:.0f}% | {row.confidence:.2f} |")  # fmt: skip


if __name__ == "__main__":
    main()
