"""Training: `cad-train fit` (one process) or under torchrun (DistributedDataParallel).

`fit` composes four parts, each in its own module: the data (loaders.py), the model and its mean
teacher (below), one epoch and validation (loop.py), checkpoints and logs (checkpoint.py)."""

from __future__ import annotations

import copy
import json
import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
import torch.distributed as dist
from torch.utils.data import DataLoader, DistributedSampler

from cad_train.data.samples import CADDataset, SampleRef
from cad_train.training.checkpoint import (
    METRICS_FIELDS,
    forget_epochs_after,
    initial_weights,
    log_row,
    save_checkpoint,
    tensorboard,
)
from cad_train.training.config import CADConfig
from cad_train.training.devices import init_distributed, place
from cad_train.training.loaders import epoch_sampler, make_loader, training_set
from cad_train.training.loop import Run, evaluate, train_epoch
from cad_train.training.model import build_model, input_kind

log = logging.getLogger(__name__)


@dataclass
class Data:
    """What an epoch draws from: the (possibly capped) training samples and the loaders."""

    train_refs: list[SampleRef]
    val_refs: list[SampleRef]
    train_loader: DataLoader
    val_loader: DataLoader | None
    sampler: object | None  # a DistributedSampler needs set_epoch each epoch

    def summary(self, extra: dict | None, init: Path | None) -> dict:
        return {
            **(extra or {}),
            "train_samples": len(self.train_refs),
            "val_samples": len(self.val_refs),
            "labeled_train_samples": sum(r.labeled for r in self.train_refs),
            **({"init": Path(init).name} if init else {}),
        }


def fit(
    cfg: CADConfig,
    train_refs: list[SampleRef],
    val_refs: list[SampleRef],
    out: Path,
    device_name: str = "cpu",
    resume: bool = False,
    data_summary: dict | None = None,
    init: Path | None = None,
) -> Path:
    """Trains, validating each epoch; returns the best checkpoint's path. `init`: start from the
    weights of another checkpoint of the same architecture (fine-tuning), with a fresh schedule."""
    rank, world, device = init_distributed(device_name)
    torch.manual_seed(cfg.train.seed)
    data = prepare_data(cfg, train_refs, val_refs, rank, world)
    run = prepare_run(cfg, data.train_refs, init, device, rank, world)
    checkpoints = out / "checkpoints"
    summary = data.summary(data_summary, init)
    start_epoch, best = restore(run, checkpoints / "last.pt", out) if resume else (0, float("inf"))
    if rank == 0:
        prepare_folder(out, cfg, summary)
    writer = tensorboard(out) if rank == 0 else None
    for epoch in range(start_epoch, cfg.train.epochs):
        if isinstance(data.sampler, DistributedSampler):
            data.sampler.set_epoch(epoch)
        lr = run.scheduler.get_last_lr()[0]
        row = {"epoch": epoch, **train_epoch(run, data.train_loader, epoch), "lr": lr}
        if rank == 0:
            best = finish_epoch(run, data, row, best, out, summary, writer)
        if world > 1:
            dist.barrier()
    if world > 1:
        dist.destroy_process_group()
    return checkpoints / "best.pt"


def prepare_data(cfg: CADConfig, train_refs: list[SampleRef], val_refs: list[SampleRef], rank: int, world: int) -> Data:
    """The loaders. `max_samples_per_epoch` caps an epoch: the samples drawn when a sampler draws the
    epoch (labeled_share, samples_per_epoch), else the training samples kept."""
    t = cfg.train
    drawn = t.labeled_share is not None or t.samples_per_epoch is not None
    if t.max_samples_per_epoch and not drawn:
        rng = np.random.default_rng(t.seed)
        train_refs = [train_refs[i] for i in sorted(rng.permutation(len(train_refs))[: t.max_samples_per_epoch])]
    train_set = training_set(train_refs, cfg)
    sampler = DistributedSampler(train_set, world, rank, shuffle=True, seed=t.seed) if world > 1 else None
    if drawn:
        if world > 1:
            raise ValueError("train.labeled_share and samples_per_epoch are not available under torchrun")
        samples = t.samples_per_epoch or len(train_refs)
        samples = min(samples, t.max_samples_per_epoch) if t.max_samples_per_epoch else samples
        sampler = epoch_sampler(train_refs, t.labeled_share, samples, t.seed)
    val_set = CADDataset(val_refs, cfg.grid, cfg.model.num_history, input_kind(cfg.model)) if val_refs else None
    return Data(
        train_refs,
        val_refs,
        make_loader(train_set, cfg, shuffle=True, sampler=sampler),
        make_loader(val_set, cfg, shuffle=False) if val_set is not None else None,
        sampler,
    )


def prepare_run(
    cfg: CADConfig, train_refs: list[SampleRef], init: Path | None, device: torch.device, rank: int, world: int
) -> Run:
    """The model (from `init`'s weights when given), its mean teacher when unlabelled samples train
    it, the optimizer and the schedule."""
    model = build_model(cfg.grid, cfg.model)
    if init is not None:
        try:
            model.load_state_dict(initial_weights(Path(init), model))
        except (KeyError, RuntimeError) as error:
            raise ValueError(f"{init}: not a checkpoint of this model configuration ({error})") from None
        log.info("weights from %s", init)
    model = place(model, input_kind(cfg.model), device)
    teacher = None
    if cfg.loss.unlabeled_mode == "teacher" and any(not r.labeled for r in train_refs):
        teacher = copy.deepcopy(model).eval()  # evaluated as the exported model is: running statistics
        for p in teacher.parameters():
            p.requires_grad_(False)
    if world > 1:
        model = torch.nn.parallel.DistributedDataParallel(
            model, device_ids=[device.index] if device.type == "cuda" else None
        )
    optimizer = torch.optim.AdamW(model.parameters(), lr=cfg.train.lr, weight_decay=cfg.train.weight_decay)
    scheduler = torch.optim.lr_scheduler.CosineAnnealingLR(optimizer, T_max=cfg.train.epochs)
    return Run(cfg, model, optimizer, scheduler, device, rank, world, teacher)


def restore(run: Run, last: Path, out: Path) -> tuple[int, float]:
    """(first epoch, best validation MAE) after the checkpoint `last`, or a fresh start without one."""
    if not last.exists():
        return 0, float("inf")
    state = torch.load(last, map_location=run.device, weights_only=False)
    run.net.load_state_dict(state["model"])
    run.optimizer.load_state_dict(state["optimizer"])
    run.scheduler.load_state_dict(state["scheduler"])
    if run.teacher is not None:  # the teacher is not checkpointed: it restarts as the resumed model
        run.teacher.load_state_dict(run.net.state_dict())
    if run.rank == 0:
        forget_epochs_after(out / "metrics.csv", state["epoch"])
    log.info("resumed from epoch %d", state["epoch"])
    return state["epoch"] + 1, state["best_val_mae"]


def prepare_folder(out: Path, cfg: CADConfig, summary: dict) -> None:
    checkpoints = out / "checkpoints"
    checkpoints.mkdir(parents=True, exist_ok=True)
    for stale in checkpoints.glob(".*.tmp"):  # a write cut by kill -9 (this run is the folder's only writer)
        stale.unlink()
    cfg.save(out / "config.yaml")
    (out / "data.json").write_text(json.dumps(summary, indent=1))


def finish_epoch(run: Run, data: Data, row: dict, best: float, out: Path, summary: dict, writer) -> float:
    """Validation, the metrics row, last.pt and (when it improved) best.pt; returns the best MAE."""
    if data.val_loader is not None:
        scores = evaluate(run.net, data.val_loader, run.config.grid, run.device)
        row.update({f"val_{k}": v for k, v in scores.items() if f"val_{k}" in METRICS_FIELDS})
    log_row(out / "metrics.csv", row, writer)
    mae = row.get("val_total_mae", row["train_loss"])
    checkpoints = out / "checkpoints"
    save_checkpoint(checkpoints / "last.pt", run, row["epoch"], min(best, mae), summary)
    if mae < best:
        best = mae
        save_checkpoint(checkpoints / "best.pt", run, row["epoch"], best, summary)
    log.info("epoch %d: %s", row["epoch"], {k: round(v, 4) if isinstance(v, float) else v for k, v in row.items()})
    return best
