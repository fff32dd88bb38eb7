"""Which frames train, which validate, and which keep their labels."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import yaml

from cad_train.data.kitti import Sequence, find_sequences
from cad_train.data.samples import SampleRef

VALIDATION_SHARE = 0.1  # of each labelled sequence, at its end, when the data has no val split


def _benchmark_entries(root: Path) -> dict[str, dict]:
    path = root / "benchmark.yaml"
    if not path.exists():
        return {}
    return {s["sequence"]: s for s in yaml.safe_load(path.read_text())["sequences"]}


def _frames(sequence: Sequence, stride: int) -> range:
    return range(0, len(sequence), stride)


def select(
    data: list[str | Path],
    unlabeled: list[str | Path],
    labeled_fraction: float = 1.0,
    labeled_frames: set[str] | None = None,
    stride: int = 1,
    seed: int = 0,
    include_unlabeled: bool = True,
    rest_unlabeled: bool = False,
) -> tuple[list[SampleRef], list[SampleRef]]:
    """(training refs, validation refs).

    Sequences under `data` are labelled, unless a benchmark.yaml beside them says `labeled: false`;
    with a benchmark.yaml its splits decide train and val (and an entry's `stride` thins its
    sequence further: recorded navigation runs), otherwise the last 10% of every labelled
    sequence validates (its labelled frames; a frame without a label file trains unlabelled).
    `unlabeled` folders (KITTI layout, or bags converted by cad_train.data.bags)
    add unlabelled frames (`include_unlabeled=False` drops the benchmark set's own unlabelled
    sequences too). `labeled_fraction` or an explicit set of "sequence/frame" keys keeps the
    labels of only some training frames; the other labelled frames are left out, or train
    unlabelled with `rest_unlabeled` (a study of few labels among many frames of one domain).
    """
    train, val = [], []
    for root in map(Path, data):
        entries = _benchmark_entries(root)
        for seq in find_sequences(root):
            entry = entries.get(seq.name, {})
            split = entry.get("split", "train")
            frames = list(_frames(seq, stride * int(entry.get("stride", 1))))
            if split == "test":
                continue
            if split == "val":
                val += [SampleRef(seq, i, True) for i in frames]
                continue
            if not entry.get("labeled", True):
                train += [SampleRef(seq, i, False) for i in frames] if include_unlabeled else []
                continue
            if not entries:
                cut = int(len(frames) * (1 - VALIDATION_SHARE))
                val += [SampleRef(seq, i, True) for i in frames[cut:] if seq.has_label(i)]
                frames = frames[:cut] + [i for i in frames[cut:] if not seq.has_label(i)]
            # a frame without a label file (a sequence labelled in part, with cad-label) trains unlabelled
            train += [SampleRef(seq, i, seq.has_label(i)) for i in frames]
    for root in map(Path, unlabeled):
        train += [SampleRef(seq, i, False) for seq in find_sequences(root) for i in _frames(seq, stride)]
    return keep_labels(train, labeled_fraction, labeled_frames, seed, rest_unlabeled), val


def keep_labels(
    refs: list[SampleRef], fraction: float, keys: set[str] | None, seed: int, rest_unlabeled: bool = False
) -> list[SampleRef]:
    labeled = [r for r in refs if r.labeled]
    if keys is not None:
        chosen = {id(r) for r in labeled if f"{r.sequence.name}/{r.index:06d}" in keys}
    elif fraction < 1.0:
        order = np.random.default_rng(seed).permutation(len(labeled))
        count = max(1, round(fraction * len(labeled))) if fraction > 0 else 0  # 0: no labels at all
        chosen = {id(labeled[i]) for i in order[:count]}
    else:
        return refs
    if rest_unlabeled:
        return [r if not r.labeled or id(r) in chosen else replace(r, labeled=False) for r in refs]
    return [r for r in refs if not r.labeled or id(r) in chosen]


def benchmark_refs(root: Path, stride: int, **match) -> list[SampleRef]:
    """Frames of the benchmark-set sequences whose entry matches (split, group, labeled)."""
    if not (root / "benchmark.yaml").exists():
        raise FileNotFoundError(f"{root}: no benchmark.yaml (made by `cad-sim benchmark`)")
    entries = {s["sequence"]: s for s in yaml.safe_load((root / "benchmark.yaml").read_text())["sequences"]}
    out = []
    for seq in find_sequences(root):
        entry = entries.get(seq.name, {})
        if entry and all(entry.get(k, True if k == "labeled" else None) == v for k, v in match.items()):
            out += [SampleRef(seq, i, match.get("labeled", True)) for i in range(0, len(seq), stride)]
    return out
