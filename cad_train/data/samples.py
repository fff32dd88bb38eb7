"""Pillarized samples for training: the current frame, its f history frames and its label."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch.utils.data import Dataset

from cad_layer import GridSpec, pillar_stats, pillarize
from cad_layer.decode import depth_to_class
from cad_train.data.kitti import Sequence, resample_confidence, resample_directions


@dataclass(frozen=True)
class SampleRef:
    sequence: Sequence
    index: int
    labeled: bool


class CADDataset(Dataset):
    """Each item: the network's input for frames [i, i-1, ..., i-f] (the earliest frame repeats at
    the start of a sequence), the label as radial classes, and whether it counts as labelled. The
    input is the pillarizer's points ("points") or the per-pillar statistics ("pillar_stats"),
    cad_train.training.model.input_kind."""

    def __init__(
        self,
        refs: list[SampleRef],
        grid: GridSpec,
        num_history: int,
        input_kind: str = "points",
        augment: bool = False,
        thin_points: float = 0.0,
        min_confidence: float = 0.5,
    ):
        if not refs:
            raise ValueError("no samples: check the data folders and the split")
        if input_kind not in ("points", "pillar_stats"):
            raise ValueError(f"input_kind must be points or pillar_stats, got {input_kind!r}")
        self.refs, self.grid, self.num_history, self.input_kind = refs, grid, num_history, input_kind
        self.augment = augment  # draws from torch's generator: DataLoader seeds it per worker and epoch
        self.thin_points = thin_points
        self.min_confidence = min_confidence  # an auto-label's directions below it do not teach

    def __len__(self) -> int:
        return len(self.refs)

    def frames_of(self, ref: SampleRef) -> tuple[list[np.ndarray], list[np.ndarray]]:
        history = [max(ref.index - k, 0) for k in range(self.num_history + 1)]
        return [ref.sequence.scan(i) for i in history], [ref.sequence.poses[i] for i in history]

    def __getitem__(self, item: int) -> dict:
        ref = self.refs[item]
        frames, poses = self.frames_of(ref)
        if self.thin_points > 0:
            frames = thinned(frames, self.thin_points * torch.rand(()).item())
        model_frame = ref.sequence.model_frame
        mirror, shift = False, 0
        if self.augment:
            mirror, shift = bool(torch.randint(2, ()).item()), int(torch.randint(self.grid.num_directions, ()).item())
        if self.input_kind == "pillar_stats":
            # On the dense statistics the same augmentation is a flip and a roll along directions
            # (equal to moving the points, to float rounding at bin edges: tests/test_cpu_model.py).
            stats = pillar_stats(frames, poses, self.grid, model_frame)
            if mirror or shift:
                stats = np.ascontiguousarray(relabel(stats.transpose(2, 0, 1, 3), mirror, shift).transpose(1, 2, 0, 3))
            inputs = {"stats": torch.from_numpy(stats)}
        else:
            if mirror or shift:
                frames, poses, model_frame = mirrored_and_turned(frames, poses, model_frame, mirror, shift, self.grid)
            batch = pillarize(frames, poses, self.grid, model_frame)
            inputs = {
                "features": torch.from_numpy(batch.features),
                "pillar_index": torch.from_numpy(batch.pillar_index),
            }
        depths = np.full(self.grid.num_directions, self.grid.radius)
        categories = np.zeros(self.grid.num_directions, np.uint8)
        weight = np.ones(self.grid.num_directions, np.float32)
        has_label = ref.sequence.has_label(ref.index)
        if has_label:
            depths, cats = resample_directions(
                ref.sequence.depths(ref.index), self.grid.num_directions, ref.sequence.categories(ref.index)
            )
            categories = cats if cats is not None else categories
            depths, categories = relabel(depths, mirror, shift), relabel(categories, mirror, shift)
            confidence = ref.sequence.confidence(ref.index)
            if confidence is not None:
                sure = resample_confidence(confidence, self.grid.num_directions) >= self.min_confidence
                weight = relabel(sure.astype(np.float32), mirror, shift)
        depths_t = torch.from_numpy(np.minimum(depths, self.grid.radius))
        return {
            **inputs,
            "labels": depth_to_class(depths_t, self.grid),
            "depths": depths_t,
            "categories": torch.from_numpy(categories.astype(np.int64)),
            "weight": torch.from_numpy(np.ascontiguousarray(weight)),
            "labeled": ref.labeled and has_label,
            "has_label": has_label,
            "key": f"{ref.sequence.name}/{ref.index:06d}",
        }


def thinned(frames: list[np.ndarray], drop: float) -> list[np.ndarray]:
    """Each frame without a random `drop` share of its points (torch's generator, as the rest of the
    augmentation): the same scene seen by a sparser sensor. The labels stay: the world is the same."""
    return [frame[torch.rand(len(frame)).numpy() >= drop] for frame in frames]


def turn(mirror: bool, shift: int, grid: GridSpec) -> np.ndarray:
    """The 4x4 map of an augmented sample: y -> -y when mirrored, then a yaw of `shift` direction bins."""
    angle = shift * 2.0 * np.pi / grid.num_directions
    c, s = np.cos(angle), np.sin(angle)
    m = np.eye(4)
    m[:2, :2] = [[c, -s], [s, c]]
    return m @ np.diag([1.0, -1.0 if mirror else 1.0, 1.0, 1.0])


def mirrored_and_turned(frames, poses, model_frame, mirror: bool, shift: int, grid: GridSpec):
    """The same scene mirrored (left <-> right) and turned about the LiDAR's axis by whole direction
    bins: its labels are then exactly `relabel`ed ones (bin centres are symmetric about phi = 0).
    Every frame's points move by A, poses and the mount are conjugated (A pose A^-1), so the history
    still lines up and the ground stays where it was."""
    a = turn(mirror, shift, grid)
    inverse = np.linalg.inv(a)
    moved = []
    for frame in frames:
        out = frame.copy()
        out[:, :3] = (frame[:, :3].astype(np.float64) @ a[:3, :3].T).astype(np.float32)
        moved.append(out)
    return moved, [a @ pose @ inverse for pose in poses], a @ model_frame @ inverse


def relabel(values: np.ndarray, mirror: bool, shift: int) -> np.ndarray:
    """Per-direction values (directions on axis 0) of the mirrored and turned scene: ray j -> N-1-j,
    then j -> j + shift."""
    return np.roll(values[::-1] if mirror else values, shift, axis=0)


def collate(samples: list[dict], pillars_per_sample: int) -> dict:
    """Stack pillar statistics, or concatenate points, offsetting each sample's pillar indices into
    its own block."""
    if "stats" in samples[0]:
        inputs = {"stats": torch.stack([s["stats"] for s in samples])}
    else:
        offsets = [torch.full_like(s["pillar_index"], b * pillars_per_sample) for b, s in enumerate(samples)]
        inputs = {
            "features": torch.cat([s["features"] for s in samples]),
            "pillar_index": torch.cat([s["pillar_index"] + o for s, o in zip(samples, offsets, strict=True)]),
        }
    return {
        **inputs,
        "labels": torch.stack([s["labels"] for s in samples]),
        "depths": torch.stack([s["depths"] for s in samples]),
        "categories": torch.stack([s["categories"] for s in samples]),
        **({"weight": torch.stack([s["weight"] for s in samples])} if "weight" in samples[0] else {}),
        "labeled": torch.tensor([s["labeled"] for s in samples]),
        "has_label": torch.tensor([s["has_label"] for s in samples]),
        "keys": [s["key"] for s in samples],
        "batch_size": len(samples),
    }


class Collate:
    """Picklable collate function for DataLoader worker processes."""

    def __init__(self, grid: GridSpec, num_history: int):
        self.pillars = (num_history + 1) * grid.num_radial * grid.num_directions

    def __call__(self, samples: list[dict]) -> dict:
        return collate(samples, self.pillars)
