"""What a training run leaves on disk and picks up again: checkpoints (whole or not at all), initial
weights for fine-tuning, the per-epoch metrics.csv and TensorBoard scalars."""

from __future__ import annotations

import csv
import io
from pathlib import Path

import torch

from cad_layer import __version__
from cad_layer.model import archive_kind, jit_load
from cad_train.data.labels import write_atomic
from cad_train.training.loop import Run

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


def initial_weights(path: Path, model: torch.nn.Module) -> dict:
    """The weights of a cad-train checkpoint, or of an exported model (TorchScript, `cad-train export`):
    its parameters and persistent buffers under the names this model has."""
    if not path.is_file():
        raise FileNotFoundError(f"no checkpoint or model at {path}")
    kind = archive_kind(path)
    if kind == "not a zip":
        raise ValueError(
            f"{path} is neither a cad-train checkpoint nor an exported model (truncated, or another file?)"
        )
    if kind == "checkpoint":
        state = torch.load(path, map_location="cpu", weights_only=False)
        if not isinstance(state, dict) or "model" not in state:
            raise ValueError(f"{path} is a torch file but not a cad-train checkpoint (no model weights in it)")
        return state["model"]
    exported = jit_load(path, {}, torch.device("cpu")).state_dict()
    names = list(model.state_dict())
    modules = {name for name, _ in model.named_modules()}
    # A network on per-pillar statistics is exported inside a wrapper that reads them (`net.`). The
    # export adds buffers to modules the network has (input scales, the SAM's frame order); a name
    # in a module it lacks is a layer of another network: a smaller network's names are a subset
    # of a larger one's, and loading them would start from half a model.
    for prefix in ("", "net."):
        held = {name[len(prefix) :] for name in exported if name.startswith(prefix)}
        if not set(names) <= held:
            continue
        foreign = sorted(n for n in held - set(names) if n.rpartition(".")[0] not in modules)
        if foreign:
            raise KeyError(f"the exported network has layers this configuration lacks: {foreign[0]}")
        return {name: exported[prefix + name] for name in names}
    raise KeyError(next(name for name in names if name not in exported and "net." + name not in exported))


def forget_epochs_after(path: Path, epoch: int) -> None:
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


def log_row(path: Path, row: dict, writer) -> None:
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


def tensorboard(out: Path):
    try:
        from torch.utils.tensorboard import SummaryWriter
    except ImportError:  # tensorboard is optional
        return None
    return SummaryWriter(str(out / "tensorboard"))
