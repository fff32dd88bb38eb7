"""Pillarized samples for training: the current frame, its f history frames and its label."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch.utils.data import Dataset

from cad_layer import GridSpec, pillarize
from cad_layer.decode import depth_to_class
from cad_train.data.kitti import Sequence, resample_directions


@dataclass(frozen=True)
class SampleRef:
    sequence: Sequence
    index: int
    labeled: bool


class CADDataset(Dataset):
    """Each item: the pillarizer's output for frames [i, i-1, ..., i-f] (the earliest frame repeats
    at the start of a sequence), the label as radial classes, and whether it counts as labelled."""

    def __init__(self, refs: list[SampleRef], grid: GridSpec, num_history: int):
        if not refs:
            raise ValueError("no samples: check the data folders and the split")
        self.refs, self.grid, self.num_history = refs, grid, num_history

    def __len__(self) -> int:
        return len(self.refs)

    def frames_of(self, ref: SampleRef) -> tuple[list[np.ndarray], list[np.ndarray]]:
        history = [max(ref.index - k, 0) for k in range(self.num_history + 1)]
        return [ref.sequence.scan(i) for i in history], [ref.sequence.poses[i] for i in history]

    def __getitem__(self, item: int) -> dict:
        ref = self.refs[item]
        frames, poses = self.frames_of(ref)
        batch = pillarize(frames, poses, self.grid, ref.sequence.model_frame)
        depths = np.full(self.grid.num_directions, self.grid.radius)
        categories = np.zeros(self.grid.num_directions, np.uint8)
        has_label = ref.sequence.has_label(ref.index)
        if has_label:
            depths, cats = resample_directions(
                ref.sequence.depths(ref.index), self.grid.num_directions, ref.sequence.categories(ref.index)
            )
            categories = cats if cats is not None else categories
        depths_t = torch.from_numpy(np.minimum(depths, self.grid.radius))
        return {
            "features": torch.from_numpy(batch.features),
            "pillar_index": torch.from_numpy(batch.pillar_index),
            "labels": depth_to_class(depths_t, self.grid),
            "depths": depths_t,
            "categories": torch.from_numpy(categories.astype(np.int64)),
            "labeled": ref.labeled and has_label,
            "has_label": has_label,
            "key": f"{ref.sequence.name}/{ref.index:06d}",
        }


def collate(samples: list[dict], pillars_per_sample: int) -> dict:
    """Concatenate points, offsetting each sample's pillar indices into its own block."""
    offsets = [torch.full_like(s["pillar_index"], b * pillars_per_sample) for b, s in enumerate(samples)]
    return {
        "features": torch.cat([s["features"] for s in samples]),
        "pillar_index": torch.cat([s["pillar_index"] + o for s, o in zip(samples, offsets, strict=True)]),
        "labels": torch.stack([s["labels"] for s in samples]),
        "depths": torch.stack([s["depths"] for s in samples]),
        "categories": torch.stack([s["categories"] for s in samples]),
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
