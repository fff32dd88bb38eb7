"""The data side of training: which samples an epoch sees, in which batches."""

from __future__ import annotations

import numpy as np
import torch
from torch.utils.data import DataLoader, WeightedRandomSampler

from cad_train.data.samples import CADDataset, Collate, SampleRef
from cad_train.training.config import CADConfig
from cad_train.training.model import input_kind


def training_set(refs: list[SampleRef], cfg: CADConfig) -> CADDataset:
    """The training samples as the config asks: the network's input kind, its augmentation."""
    return CADDataset(
        refs, cfg.grid, cfg.model.num_history, input_kind(cfg.model), cfg.train.augment, cfg.train.thin_points,
        cfg.train.min_label_confidence,
    )  # fmt: skip


def make_loader(dataset: CADDataset, cfg: CADConfig, shuffle: bool, sampler=None) -> DataLoader:
    generator = torch.Generator().manual_seed(cfg.train.seed)
    return DataLoader(
        dataset,
        batch_size=cfg.train.batch_size,
        shuffle=shuffle and sampler is None,
        sampler=sampler,
        num_workers=cfg.train.workers,
        collate_fn=Collate(dataset.grid, dataset.num_history),
        generator=generator,
        persistent_workers=cfg.train.workers > 0,
    )


def epoch_sampler(refs: list[SampleRef], share: float | None, samples: int | None, seed: int) -> WeightedRandomSampler:
    """Draws an epoch of `samples` (default len(refs)) samples with replacement: `share` of them
    labelled on average where the data has both kinds, else every sample alike."""
    labeled = np.array([r.labeled for r in refs])
    weights = np.ones(len(refs))
    if share is not None and labeled.any() and not labeled.all():
        weights = np.where(labeled, share / labeled.sum(), (1 - share) / (~labeled).sum())
    generator = torch.Generator().manual_seed(seed)
    return WeightedRandomSampler(torch.as_tensor(weights, dtype=torch.double), samples or len(refs), True, generator)
