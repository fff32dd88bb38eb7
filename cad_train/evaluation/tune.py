"""`cad-eval tune`: each baseline's parameters, chosen on the training split (never the test split).

A small grid per baseline, scored by total accuracy on every `stride`-th labelled training frame;
merged height bands merge as many history clouds as CAD's f.
"""

from __future__ import annotations

import itertools
import logging

from cad_layer.grid import GridSpec
from cad_train.evaluation.runner import evaluate
from cad_train.methods.baselines import HeightBand, PatchworkPlusPlus, PolarGroundFit
from cad_train.methods.registry import BaselineMethod

log = logging.getLogger(__name__)

MIN_HEIGHTS = (0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5)
GRIDS = {
    "height-band": [HeightBand(min_height=h) for h in MIN_HEIGHTS],
    "height-band-merged": [HeightBand(min_height=h, merged_frames=4) for h in MIN_HEIGHTS],
    "ground-fit": [
        PolarGroundFit(obstacle_height=h, drop_height=d, max_slope=s)
        for h, d, s in itertools.product((0.05, 0.08, 0.12), (0.06, 0.1, 0.2), (0.0, 0.02, 0.05, 0.15))
    ],
    "patchwork++": [PatchworkPlusPlus(obstacle_height=h) for h in (0.08, 0.15, 0.25, 0.35)],
}


def tune(selection, grid: GridSpec) -> tuple[dict[str, dict], dict[str, list]]:
    """(best parameters per baseline, every candidate's training-split accuracy)."""
    best, tried = {}, {}
    for name, candidates in GRIDS.items():
        rows = []
        for params in candidates:
            method = BaselineMethod(name, params, grid)
            accuracy = evaluate(method, selection).scores["total_accuracy"]
            rows.append({"params": params.model_dump(), "train_accuracy": accuracy})
        winner = max(rows, key=lambda r: r["train_accuracy"])
        log.info("%s: %s (%.1f%% on the training split)", name, winner["params"], 100 * winner["train_accuracy"])
        best[name], tried[name] = winner["params"], rows
    return best, tried
