"""Training: `cad-train fit` (one process) or under torchrun (DistributedDataParallel)."""

from __future__ import annotations

import copy
import csv
import io
import json
import logging
import os
import time
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
import torch.distributed as dist
from torch.utils.data import DataLoader, DistributedSampler, WeightedRandomSampler

from cad_layer import __version__
from cad_layer.decode import decode_output
from cad_layer.model import jit_load
from cad_train.common.progress import progress
from cad_train.data.labels import write_atomic
from cad_train.data.metrics import MetricAccumulator
from cad_train.data.samples import CADDataset, Collate, SampleRef
from cad_train.training.config import CADConfig
from cad_train.training.losses import semi_supervised_loss
from cad_train.training.model import build_model, input_kind, run_model

log = logging.getLogger(__name__)
METRICS_FIELDS = [
    "epoch",
    "train_loss",
    "labeled",
    "unlabeled",
    "samples_per_s",
    "seconds",
    "lr",
    "val_total_accuracy",
    "val_total_mae",
    "val_total_mae_correct",
    "val_confidence",
]


@dataclass
class Run:
    """What one training process holds."""

    config: CADConfig
    model: torch.nn.Module
    optimizer: torch.optim.Optimizer
    scheduler: torch.optim.lr_scheduler.LRScheduler
    device: torch.device
    rank: int = 0
    world: int = 1
    teacher: torch.nn.Module | None = None  # the mean teacher of unlabeled_mode teacher

    def update_teacher(self) -> None:
        moving_average(self.teacher, self.net, self.config.loss.teacher_decay)

    @property
    def net(self) -> torch.nn.Module:
        return self.model.module if isinstance(self.model, torch.nn.parallel.DistributedDataParallel) else self.model


def moving_average(average: torch.nn.Module, model: torch.nn.Module, decay: float) -> None:
    """average <- decay * average + (1 - decay) * model, parameters and buffers (BatchNorm's
    running statistics); integer buffers are copied."""
    with torch.no_grad():
        for ours, theirs in zip(average.state_dict().values(), model.state_dict().values(), strict=True):
            if ours.dtype.is_floating_point:
                ours.mul_(decay).add_(theirs.detach(), alpha=1 - decay)
            else:
                ours.copy_(theirs)


def resolve_device(name: str) -> torch.device:
    if name == "cuda" and not torch.cuda.is_available():
        raise ValueError("--device cuda: no CUDA device is available (torch.cuda.is_available() is False)")
    if name not in ("cpu", "cuda"):
        raise ValueError(f"--device must be cpu or cuda, got {name!r}")
    return torch.device(name)


def predict_depths(net: torch.nn.Module, batch: dict, grid) -> tuple[torch.Tensor, torch.Tensor | None]:
    output = run_model(net, batch)
    return decode_output(output, grid, net.regression)


def training_set(refs: list[SampleRef], cfg: CADConfig) -> CADDataset:
    """The training samples as the config asks: the network's input kind, its augmentation."""
    return CADDataset(
        refs, cfg.grid, cfg.model.num_history, input_kind(cfg.model), cfg.train.augment, cfg.train.thin_points
    )


def place(model: torch.nn.Module, kind: str, device: torch.device) -> torch.nn.Module:
    """The model on its training device; channels last for the network on pillar statistics, whose
    convolutions (oneDNN) train about 2x faster in it (docs/cpu_realtime.md)."""
    return model.to(device, memory_format=torch.channels_last) if kind == "pillar_stats" else model.to(device)


def to_device(batch: dict, device: torch.device) -> dict:
    return {k: v.to(device, non_blocking=True) if isinstance(v, torch.Tensor) else v for k, v in batch.items()}


def train_epoch(run: Run, loader: DataLoader, epoch: int) -> dict:
    run.model.train()
    total, seen, labeled, start = 0.0, 0, 0, time.perf_counter()
    for batch in progress(loader, f"epoch {epoch}", total=len(loader)):
        batch = to_device(batch, run.device)
        output = run_model(run.model, batch)
        teacher_output = None
        if run.teacher is not None and not batch["labeled"].all() and epoch >= run.config.loss.teacher_start:
            with torch.no_grad():
                teacher_output = run_model(run.teacher, batch)
        loss = semi_supervised_loss(
            output,
            batch["labels"],
            batch["labeled"],
            float(epoch),
            run.config.loss,
            run.config.model.head,
            teacher_output,
        )
        run.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        run.optimizer.step()
        if run.teacher is not None:
            run.update_teacher()
        total += loss.item() * batch["batch_size"]
        seen += batch["batch_size"]
        labeled += int(batch["labeled"].sum())
    seconds = time.perf_counter() - start
    run.scheduler.step()
    return {
        "train_loss": total / max(seen, 1),
        "labeled": labeled * run.world,
        "unlabeled": (seen - labeled) * run.world,
        "samples_per_s": seen * run.world / seconds,
        "seconds": seconds,
    }


@torch.no_grad()
def evaluate(net: torch.nn.Module, loader: DataLoader, grid, device: torch.device) -> dict:
    net.eval()
    metrics = MetricAccumulator()
    for batch in loader:
        batch = to_device(batch, device)
        depth, confidence = predict_depths(net, batch, grid)
        keep = batch["has_label"]
        if keep.any():
            metrics.add(
                depth[keep].cpu().numpy(),
                batch["depths"][keep].cpu().numpy(),
                batch["categories"][keep].cpu().numpy(),
                None if confidence is None else confidence[keep].cpu().numpy(),
            )
    return metrics.summary()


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


def initial_weights(path: Path, model: torch.nn.Module) -> dict:
    """The weights of a cad-train checkpoint, or of an exported model (TorchScript, `cad-train export`):
    its parameters and persistent buffers under the names this model has."""
    if not path.is_file():
        raise FileNotFoundError(f"no checkpoint or model at {path}")
    with zipfile.ZipFile(path) as archive:
        scripted = any(name.endswith("constants.pkl") for name in archive.namelist())
    if not scripted:
        return torch.load(path, map_location="cpu", weights_only=False)["model"]
    exported = jit_load(path, {}, torch.device("cpu")).state_dict()
    return {name: exported[name] for name in model.state_dict()}


def _init_distributed(device_name: str) -> tuple[int, int, torch.device]:
    world = int(os.environ.get("WORLD_SIZE", "1"))
    if world == 1:
        return 0, 1, resolve_device(device_name)
    backend = "nccl" if device_name == "cuda" else "gloo"
    dist.init_process_group(backend)
    rank, local = dist.get_rank(), int(os.environ.get("LOCAL_RANK", "0"))
    device = resolve_device(device_name)
    if device.type == "cuda":
        torch.cuda.set_device(local)
        device = torch.device("cuda", local)
    return rank, world, device


def write_checkpoint(state: dict, path: Path) -> None:
    """Whole or not at all (write_atomic): a kill -9 or a full disk leaves the previous checkpoint."""
    buffer = io.BytesIO()
    torch.save(state, buffer)
    write_atomic(path, buffer.getvalue())


def save_checkpoint(path: Path, run: Run, epoch: int, best: float, data_summary: dict) -> None:
    write_checkpoint(
        {
            "model": run.net.state_dict(),
            "optimizer": run.optimizer.state_dict(),
            "scheduler": run.scheduler.state_dict(),
            "epoch": epoch,
            "best_val_mae": best,
            "config": run.config.model_dump(),
            "data": data_summary,
            "version": __version__,
        },
        path,
    )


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
    rank, world, device = _init_distributed(device_name)
    torch.manual_seed(cfg.train.seed)
    grid = cfg.grid
    if cfg.train.max_samples_per_epoch:
        rng = np.random.default_rng(cfg.train.seed)
        train_refs = [
            train_refs[i] for i in sorted(rng.permutation(len(train_refs))[: cfg.train.max_samples_per_epoch])
        ]
    kind = input_kind(cfg.model)
    train_set = training_set(train_refs, cfg)
    sampler = DistributedSampler(train_set, world, rank, shuffle=True, seed=cfg.train.seed) if world > 1 else None
    if cfg.train.labeled_share is not None or cfg.train.samples_per_epoch is not None:
        if world > 1:
            raise ValueError("train.labeled_share and samples_per_epoch are not available under torchrun")
        sampler = epoch_sampler(train_refs, cfg.train.labeled_share, cfg.train.samples_per_epoch, cfg.train.seed)
    train_loader = make_loader(train_set, cfg, shuffle=True, sampler=sampler)
    val_loader = (
        make_loader(CADDataset(val_refs, grid, cfg.model.num_history, kind), cfg, shuffle=False) if val_refs else None
    )

    model = build_model(cfg.grid, cfg.model)
    if init is not None:
        try:
            model.load_state_dict(initial_weights(Path(init), model))
        except (KeyError, RuntimeError) as error:
            raise ValueError(f"{init}: not a checkpoint of this model configuration ({error})") from None
        log.info("weights from %s", init)
    model = place(model, kind, device)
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
    run = Run(cfg, model, optimizer, scheduler, device, rank, world, teacher)

    checkpoints = out / "checkpoints"
    summary = {
        **(data_summary or {}),
        "train_samples": len(train_refs),
        "val_samples": len(val_refs),
        "labeled_train_samples": sum(r.labeled for r in train_refs),
        **({"init": Path(init).name} if init else {}),
    }
    start_epoch, best = 0, float("inf")
    if resume and (checkpoints / "last.pt").exists():
        state = torch.load(checkpoints / "last.pt", map_location=device, weights_only=False)
        run.net.load_state_dict(state["model"])
        optimizer.load_state_dict(state["optimizer"])
        scheduler.load_state_dict(state["scheduler"])
        start_epoch, best = state["epoch"] + 1, state["best_val_mae"]
        if run.teacher is not None:  # the teacher is not checkpointed: it restarts as the resumed model
            run.teacher.load_state_dict(run.net.state_dict())
        if rank == 0:
            _forget_epochs_after(out / "metrics.csv", state["epoch"])
        log.info("resumed from epoch %d", state["epoch"])
    if rank == 0:
        checkpoints.mkdir(parents=True, exist_ok=True)
        for stale in checkpoints.glob(".*.tmp"):  # a write cut by kill -9 (this run is the folder's only writer)
            stale.unlink()
        cfg.save(out / "config.yaml")
        (out / "data.json").write_text(json.dumps(summary, indent=1))
    writer = _tensorboard(out) if rank == 0 else None
    for epoch in range(start_epoch, cfg.train.epochs):
        if isinstance(sampler, DistributedSampler):
            sampler.set_epoch(epoch)
        lr = scheduler.get_last_lr()[0]
        row = {"epoch": epoch, **train_epoch(run, train_loader, epoch), "lr": lr}
        if rank == 0:
            if val_loader is not None:
                scores = evaluate(run.net, val_loader, grid, device)
                row.update({f"val_{k}": v for k, v in scores.items() if f"val_{k}" in METRICS_FIELDS})
            _log_row(out / "metrics.csv", row, writer)
            mae = row.get("val_total_mae", row["train_loss"])
            save_checkpoint(checkpoints / "last.pt", run, epoch, min(best, mae), summary)
            if mae < best:
                best = mae
                save_checkpoint(checkpoints / "best.pt", run, epoch, best, summary)
            log.info("epoch %d: %s", epoch, {k: round(v, 4) if isinstance(v, float) else v for k, v in row.items()})
        if world > 1:
            dist.barrier()
    if world > 1:
        dist.destroy_process_group()
    return checkpoints / "best.pt"


def _forget_epochs_after(path: Path, epoch: int) -> None:
    """metrics.csv without the rows of epochs after the checkpoint (a kill between an epoch's row
    and its checkpoint would log that epoch twice)."""
    if not path.exists():
        return
    with path.open(newline="") as f:
        rows = [r for r in csv.DictReader(f) if int(r["epoch"]) <= epoch]
    buffer = io.StringIO()
    w = csv.DictWriter(buffer, fieldnames=METRICS_FIELDS, extrasaction="ignore")
    w.writeheader()
    w.writerows(rows)
    write_atomic(path, buffer.getvalue().encode())


def _log_row(path: Path, row: dict, writer) -> None:
    new = not path.exists()
    with path.open("a", newline="") as f:
        w = csv.DictWriter(f, fieldnames=METRICS_FIELDS, extrasaction="ignore")
        if new:
            w.writeheader()
        w.writerow(row)
    if writer is not None:
        for key, value in row.items():
            if key != "epoch" and isinstance(value, int | float):
                writer.add_scalar(key, value, row["epoch"])
        writer.flush()


def _tensorboard(out: Path):
    try:
        from torch.utils.tensorboard import SummaryWriter
    except ImportError:  # tensorboard is optional
        return None
    return SummaryWriter(str(out / "tensorboard"))
