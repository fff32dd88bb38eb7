"""Run a method over the frames of KITTI-layout sequences (each with its history) and score it.

Every selected frame is predicted; frames with a label file are scored (accuracy, MAE, Worst-K,
confidence per category; IHD where the cad-sim sidecar marks dynamic objects); `save_dir` receives
each prediction in the label format. Latency is measured per frame around `predict` alone.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

from cad_layer.grid import GridSpec
from cad_layer.outputs import polar
from cad_train.common.profiles import UGV, VehicleProfile
from cad_train.common.progress import progress
from cad_train.data.frames import to_current_frame
from cad_train.data.kitti import Sequence, resample_directions, sequence_vehicle
from cad_train.data.labels import write_depths
from cad_train.data.metrics import MetricAccumulator, ihd_hits
from cad_train.data.observability import observable_directions

# IHD looks at the same history for every method (the paper's f = 4), so single-frame methods and
# SAM-9 are judged on the same historical points.
IHD_HISTORY = 4
OBSERVABLE_HISTORY = 4  # the paper's f: observability is judged on the frames its model gets, for every method


@dataclass
class FrameRecord:
    key: str
    depths: np.ndarray
    truth: np.ndarray
    categories: np.ndarray


@dataclass
class EvalResult:
    method: str
    description: str
    scores: dict
    latency_ms: list[float]
    predicted: int
    radius: float
    records: list[FrameRecord] = field(default_factory=list)
    breakdown: dict[str, dict] = field(default_factory=dict)  # "sensor vlp16", "scenario street" -> scores

    def as_dict(self) -> dict:
        lat = np.asarray(self.latency_ms)
        return {
            "method": self.method,
            "description": self.description,
            "frames_predicted": self.predicted,
            "latency_ms_median": float(np.median(lat)) if lat.size else None,
            "latency_ms_p95": float(np.percentile(lat, 95)) if lat.size else None,
            **self.scores,
        }


def sequence_groups(sequence: Sequence) -> list[str]:
    """The breakdown keys of a sequence: its sensor and its scenario, where its metadata names them."""
    config = sequence.meta.get("config", {})
    sensor = sequence.meta.get("sensor", {}).get("name") or config.get("sensor")
    return [f"{kind} {name}" for kind, name in (("sensor", sensor), ("scenario", config.get("scenario"))) if name]


def dynamic_ids(sequence: Sequence) -> np.ndarray:
    return np.array([o["id"] for o in sequence.meta.get("objects", []) if o.get("dynamic")], dtype=np.uint32)


class FrameCache:
    """Scans and object ids of one sequence, loaded once while the history window slides."""

    def __init__(self, sequence: Sequence):
        self.sequence = sequence
        self.scan = lru_cache(maxsize=32)(sequence.scan)
        self.objects = lru_cache(maxsize=32)(self._objects)

    def _objects(self, index: int) -> np.ndarray | None:
        path = self.sequence.path / "cad" / f"{self.sequence.scans[index].stem}.object"
        return np.fromfile(path, dtype="<u4") if path.exists() else None


def history_dynamic_points(cache: FrameCache, history: list[int], dynamic: np.ndarray, grid: GridSpec):
    """(direction index, range) in the current frame of the history frames' dynamic-object points."""
    current, frames, poses = history[0], [], []
    for index in sorted(set(history[1:]) - {current}):
        ids = cache.objects(index)
        if ids is None:
            return None
        points = cache.scan(index)
        if ids.size != len(points):
            raise ValueError(f"{cache.sequence.path}: frame {index} has {len(points)} points but {ids.size} object ids")
        frames.append(points[np.isin(ids, dynamic)])
        poses.append(cache.sequence.poses[index])
    if not frames:
        return np.zeros(0, np.int64), np.zeros(0)
    moved = to_current_frame([np.zeros((0, 4)), *frames], [cache.sequence.poses[current], *poses])[1:]
    index, ranges = polar(np.concatenate(moved), grid.num_directions)
    near = ranges < grid.radius
    return index[near], ranges[near]


def evaluate(
    method,
    selection: list[tuple[Sequence, list[int]]],
    save_dir: Path | None = None,
    keep_records: bool = False,
    default_vehicle: VehicleProfile = UGV,
) -> EvalResult:
    """`selection`: (sequence, frame indices) pairs, each frame predicted from frames i, i-1, ..."""
    scores, latency, records, predicted = MetricAccumulator(), [], [], 0
    groups: dict[str, MetricAccumulator] = {}
    total = sum(len(frames) for _, frames in selection)
    items = ((seq, i) for seq, frames in selection for i in frames)
    caches: dict[Path, FrameCache] = {}
    for seq, i in progress(items, f"cad-eval {method.name}", total):
        cache = caches.setdefault(seq.path, FrameCache(seq))
        history = [max(i - k, 0) for k in range(method.num_frames)]
        frames, poses = [cache.scan(j) for j in history], [seq.poses[j] for j in history]
        vehicle = sequence_vehicle(seq, default_vehicle)
        start = time.perf_counter()
        depths, confidence = method.predict(frames, poses, vehicle, seq.mount)
        latency.append(1e3 * (time.perf_counter() - start))
        predicted += 1
        if save_dir is not None:
            (save_dir / seq.name).mkdir(parents=True, exist_ok=True)
            write_depths(save_dir / seq.name / f"{seq.scans[i].stem}.data", depths)
        if not seq.has_label(i):
            continue
        truth, cats = resample_directions(seq.depths(i), method.num_directions, seq.categories(i))
        truth = np.minimum(truth, method.radius)
        cats = np.zeros(len(truth), np.uint8) if cats is None else cats
        window = [max(i - k, 0) for k in range(OBSERVABLE_HISTORY + 1)]
        observable = observable_directions(
            [cache.scan(j) for j in window], [seq.poses[j] for j in window], truth, method.radius, seq.model_frame
        )
        scores.add(depths, truth, cats, confidence, observable)
        for key in sequence_groups(seq):
            groups.setdefault(key, MetricAccumulator()).add(depths, truth, cats, confidence, observable)
        dynamic = dynamic_ids(seq)
        if dynamic.size:
            window = [max(i - k, 0) for k in range(IHD_HISTORY + 1)]
            hist = history_dynamic_points(cache, window, dynamic, method.grid)
            if hist is not None:
                scores.add_ihd(*ihd_hits(depths, truth, *hist))
        if keep_records:
            records.append(FrameRecord(f"{seq.name}/{seq.scans[i].stem}", depths, truth, cats))
    if predicted == 0:
        raise ValueError("no frames selected")
    summary = scores.summary() if scores.errors else {"frames": 0}
    breakdown = {key: groups[key].summary() for key in sorted(groups)} if len(groups) > 2 else {}
    return EvalResult(method.name, method.description, summary, latency, predicted, method.radius, records, breakdown)
