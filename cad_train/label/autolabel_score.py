"""How close the offline labeller comes to cad-sim's exact ground truth, and to the hand labels of
the real OS1-128 frames (tests, tools/autolabel_check.py)."""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import numpy as np

from cad_train.data.kitti import Sequence
from cad_train.data.labels import CATEGORY_NAMES, CONFIDENCE_SUFFIX, read_confidence
from cad_train.data.observability import observable_directions

HAND_LABELLED = Path(__file__).resolve().parents[2] / "tests" / "data" / "real" / "ouster_os1_128_street"
WITHIN = 0.5  # m
TRUSTED = 0.5  # confidence at and above which a direction counts as labelled (below: abstained)


def score_against_truth(recording: Sequence, labelled: Sequence, radius: float = 15.0) -> dict:
    """Shares within WITHIN of the exact border: on observable directions; on those the labeller
    trusts; per category of the truth (trusted ones); and the share of observable ones it abstains on."""
    hits = seen = trusted_hits = trusted = 0
    per_category = defaultdict(lambda: [0, 0])
    for i in range(len(recording)):
        truth, categories = recording.depths(i), recording.categories(i)
        history = [max(i - k, 0) for k in range(5)]
        frames, poses = [recording.scan(j) for j in history], [recording.poses[j] for j in history]
        observable = observable_directions(frames, poses, truth, radius, recording.model_frame)
        confidence = read_confidence(labelled.path / "cad" / f"{recording.scans[i].stem}{CONFIDENCE_SUFFIX}")
        good = np.abs(labelled.depths(i) - truth) <= WITHIN
        keep = observable & (confidence >= TRUSTED)
        hits, seen = hits + int(good[observable].sum()), seen + int(observable.sum())
        trusted_hits, trusted = trusted_hits + int(good[keep].sum()), trusted + int(keep.sum())
        for c, name in enumerate(CATEGORY_NAMES):
            mask = keep & (categories == c)
            per_category[name][0] += int(good[mask].sum())
            per_category[name][1] += int(mask.sum())
    return {
        "observable": hits / max(seen, 1),
        "trusted": trusted_hits / max(trusted, 1),
        "abstain": 1 - trusted / max(seen, 1),
        "categories": {k: (v[0] / v[1], v[1]) for k, v in per_category.items() if v[1]},
    }


def real_agreement(out: Path, recording: Path = HAND_LABELLED) -> dict:
    """The labeller on a hand-labelled real recording (by default the three OS1-128 frames: a car,
    0.5 m of travel), scored against its hand labels as score_against_truth scores cad-sim's."""
    from cad_layer import GridSpec
    from cad_train.data.kitti import sequence_vehicle
    from cad_train.label.autolabel import AutolabelSettings, autolabel

    labelled = Sequence(recording)
    settings = AutolabelSettings(grid=GridSpec(radius=15.0, num_directions=len(labelled.depths(0))))
    return score_against_truth(labelled, Sequence(autolabel(labelled, out, sequence_vehicle(labelled), settings)))
