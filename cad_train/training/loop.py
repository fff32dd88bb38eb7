"""One epoch of training and one pass of validation, on what a training process holds (Run)."""

from __future__ import annotations

import time
from dataclasses import dataclass

import torch
from torch.utils.data import DataLoader

from cad_layer.decode import decode_output
from cad_train.common.progress import progress
from cad_train.data.metrics import MetricAccumulator
from cad_train.training.config import CADConfig
from cad_train.training.devices import to_device
from cad_train.training.losses import semi_supervised_loss
from cad_train.training.model import run_model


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
    average_states(average.state_dict(), model.state_dict(), decay)


def average_states(average: dict, current: dict, decay: float) -> None:
    """moving_average on state dicts of the same keys, in place in `average`."""
    with torch.no_grad():
        for ours, theirs in zip(average.values(), current.values(), strict=True):
            if ours.dtype.is_floating_point:
                ours.mul_(decay).add_(theirs.detach(), alpha=1 - decay)
            else:
                ours.copy_(theirs)


def predict_depths(net: torch.nn.Module, batch: dict, grid) -> tuple[torch.Tensor, torch.Tensor | None]:
    output = run_model(net, batch)
    return decode_output(output, grid, net.regression)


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
        weight = batch.get("weight")  # auto-labels' unsure directions at 0; all 1: the plain mean
        loss = semi_supervised_loss(
            output,
            batch["labels"],
            batch["labeled"],
            float(epoch),
            run.config.loss,
            run.config.model.head,
            teacher_output,
            None if weight is None or bool((weight == 1).all()) else weight,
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
