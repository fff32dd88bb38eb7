"""The long-lived training run: `cad-train run NAME` starts it or resumes it, on any machine.

Its whole state is small and lives in the repository, models/training/NAME/:
- run.yaml: the preset and the stream's settings, fixed at the start (a resume with others is refused);
- state.pt: the weights, their running average (the candidate that gets exported), the optimiser,
  the world cursor (every world below it has trained) and the counters;
- metrics.csv: one row per checkpoint: hours, samples, distinct worlds, loss, validation.
Worlds are drawn anew (cad_train.sim.draw) by worker processes, never stored: the cursor is all a
resume needs to go on with worlds it has not seen.
"""

from __future__ import annotations

import contextlib
import copy
import csv
import io
import logging
import signal
import time
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
import torch
import yaml
from pydantic import Field, model_validator

from cad_layer import __version__
from cad_train.common.strict import Strict
from cad_train.data.labels import write_atomic
from cad_train.data.metrics import MetricAccumulator
from cad_train.sim.draw import VALIDATION_STREAM
from cad_train.training.checkpoint import initial_weights, write_checkpoint
from cad_train.training.config import CADConfig
from cad_train.training.devices import place, resolve_device, to_device
from cad_train.training.long_run.stream import (
    LOW_CURBS,
    MountError,
    SamplePool,
    StreamSpec,
    StreetVariety,
    WorldProducers,
    as_training_sample,
)
from cad_train.training.loop import average_states, moving_average, predict_depths
from cad_train.training.losses import semi_supervised_loss
from cad_train.training.model import build_model, input_kind, run_model

log = logging.getLogger(__name__)
RUNS = Path("models/training")
METRICS = ["utc", "hours", "steps", "samples", "worlds", "train_loss", "samples_per_s", "device",
           "val_accuracy", "val_mae", "val_confidence", "val_observable_accuracy", "val_start_accuracy"]  # fmt: skip


def _share(description: str):
    """A share in [0, 1] of the training worlds, 0 (off) unless a run's config sets it."""
    return Field(0.0, ge=0.0, le=1.0, description=description)


def _flag(description: str):
    """A fix to the training worlds, off unless a run's config turns it on (older runs keep their worlds)."""
    return Field(False, description=description)


class RunSettings(Strict):
    preset: CADConfig
    run_seed: int = Field(0, ge=0)
    frames: tuple[int, int] = Field((12, 20), description="frames per drawn world (a few seconds of driving)")
    frame_stride: int = Field(2, ge=1, description="every n-th frame of a world is a sample")
    pool: int = Field(384, ge=8, description="samples kept for reuse (float16, ~3.4 MB each at 128 x 384)")
    start_pool: int = Field(32, ge=1, description="samples in the pool before the first step")
    epoch_samples: int = Field(2400, ge=1, description="the loss schedule's epoch, in samples seen")
    warmup_steps: int = Field(200, ge=0)
    ema_decay: float = Field(0.999, ge=0.0, lt=1.0, description="the candidate: a running average of the weights")
    soup_from: int | None = Field(
        None, ge=0, description="the soup: the mean of the running average at every checkpoint from this many "
        "samples on (a uniform average over hours, not minutes); None: none kept",
    )  # fmt: skip
    checkpoint_minutes: float = Field(10.0, gt=0.0)
    val_worlds: int = Field(28, ge=1, description="held-out worlds of the validation stream")
    val_stride: int = Field(6, ge=1)
    distinct_worlds: int | None = Field(
        None, ge=1, description="cycle through this many training worlds (the learning-curve study); None: no end"
    )
    unobservable_weight: float = Field(
        1.0, ge=0.0, le=1.0, description="weight in the loss of directions whose border the frames do not show"
    )
    history_repeat: float = Field(
        0.0, ge=0.0, le=1.0,
        description="share of drawn samples whose older history slots repeat a newer frame, as at a start",
    )  # fmt: skip
    still_share: float = _share("share of worlds whose ego waits in place")
    mount_error_tilt_deg: float = Field(
        0.0, ge=0.0, le=10.0, description="training worlds' recorded mounts off in roll and pitch by up to this"
    )
    mount_error_height_m: float = Field(
        0.0, ge=0.0, le=0.5, description="training worlds' recorded mounts off in height by up to this"
    )
    foliage_depth_m: float = Field(
        0.0, ge=0.0, le=2.0,
        description="training worlds' returns from foliage reach into it by a mean depth drawn up to this (m)",
    )  # fmt: skip
    foliage_gaps: float = Field(
        0.0, ge=0.0, le=0.9,
        description="training worlds' foliage lets a share of the beams through to what lies behind, drawn up to this",
    )  # fmt: skip
    low_curb_share: float = _share("share of training streets and parking lots with low curbs (low_curb_heights_m)")
    low_curb_heights_m: tuple[float, float] = Field(
        LOW_CURBS, description="the low curbs' heights (m), uniform per world within this range"
    )
    sidewalk_cross_slope: float = Field(
        0.0, ge=0.0, le=0.08, description="training streets' sidewalks rise away from the road by up to this"
    )
    hedges: float = _share(
        "training streets' sidewalk edges are lined by hedges, a share per world "
        "drawn up to this",
    )  # fmt: skip
    head_on: float = _share(
        "share of training worlds whose ego drives head-on at a border (a drop "
        "where the world has one in reach), stopping 0.3-7 m before it",
    )  # fmt: skip
    head_on_still: float = _share(
        "share of the head-on worlds whose ego waits 0.3-7 m before the border, "
        "as a robot stopped at an edge does",
    )  # fmt: skip
    tall_mounts: float = _share("share of training robot worlds whose LiDAR sits 1.2-2.2 m up, on a mast")
    tall_mounts_mast: bool = _flag(
        "those robots are as tall as their mast (VehicleProfile.mast_height): canopies below "
        "its top block",
    )  # fmt: skip
    tall_mount_streets: float = _share(
        "share of the tall-mount robot worlds redrawn as a street, the robot on "
        "its sidewalk (the kerb beside it inside a mast's blind ring)",
    )  # fmt: skip
    tall_mount_bodies_stay: bool = _flag(
        "a tall-mount robot's drawn body keeps its top's height above the ground, the LiDAR "
        "on a thin mast above it (off: the body's top stays just below the LiDAR, a column hiding the ground)",
    )  # fmt: skip
    van_bodies: float = _share(
        "share of the training car worlds with a body whose body is a van's "
        "flat roof, which hides the road from 4.5 m to beyond R ahead (cad_train.sim.draw.van_body)",
    )  # fmt: skip
    tilted_mounts: float = _share(
        "share of training robot worlds whose LiDAR is pitched 6-20 degrees "
        "down, the recorded mount saying so",
    )  # fmt: skip
    grass_on_its_ground: bool = _flag(
        "training worlds' grass returns from blades standing on the ground below them "
        "(SensorEffects.grass_on_its_ground; off: beams ending on a ditch's grassy wall came back over the ditch)",
    )  # fmt: skip
    walkers_keep_clear: bool = _flag(
        "training worlds' people and cyclists whose lane would take them through the ego cross "
        "it earlier or later (SensorEffects.walkers_keep_clear; off: 2% of the frames had a walker inside the ego)",
    )  # fmt: skip
    objects_on_the_ground: bool = _flag(
        "training worlds' people and cyclists keep off voids and walls over a void go down into it "
        "(SensorEffects.objects_on_the_ground; off: a person could walk on air beside the stair hall's stairs)",
    )  # fmt: skip
    objects_off_the_path: bool = _flag(
        "no static object of the training worlds stands where the ego drives (SensorEffects.objects_off_the_path; "
        "off: the canal's ego could drive through a bollard)",
    )  # fmt: skip
    path_objects: float = _share(
        "share of training robot worlds with 1-3 barriers, tables, benches, chairs, "
        "bins, cones, bollards or signs dropped on the way ahead of where the sequence ends (sim.path_objects)",
    )  # fmt: skip
    warm_start: str | None = Field(
        None, description="a run under models/training whose running average seeds the tensors of the same name "
        "and shape when this run starts, or a model file (*.pt: a cad-train checkpoint or an export) whose weights do",
    )  # fmt: skip
    first_world: int = Field(
        0, ge=0, description="the world index the training stream begins at: a branch of a run draws worlds its "
        "source never saw (validation worlds stay the source's)",
    )  # fmt: skip
    schedule_from: int = Field(
        0, ge=0, description="samples the loss schedule counts before this run's first: a branch of a trained "
        "model goes on with its schedule (the cross-entropy ramp) instead of starting it again",
    )  # fmt: skip
    warm_started: dict | None = Field(None, description="what the warm start took, written when the run started")
    amended: list[dict] = Field(default_factory=list, description="settings changed on a resume (--amend), and when")

    @model_validator(mode="after")
    def _flags_fit_the_history(self) -> RunSettings:
        if self.history_repeat > 0 and self.unobservable_weight < 1:
            raise ValueError("history_repeat > 0 needs unobservable_weight 1: the observable flags come from the "
                             "full history, not from the repeated one")  # fmt: skip
        return self

    @model_validator(mode="after")
    def _low_curbs_are_a_range(self) -> RunSettings:
        low, high = self.low_curb_heights_m
        if not 0.0 < low < high <= 0.3:
            raise ValueError(f"low_curb_heights_m must be 0 < low < high <= 0.3 m, not {self.low_curb_heights_m}")
        return self

    def spec(self) -> StreamSpec:
        model = self.preset.model
        return StreamSpec(
            self.run_seed, self.preset.grid, model.num_history, self.frames, self.frame_stride, self.distinct_worlds,
            self.still_share, self.mount_error(), foliage_depth_m=self.foliage_depth_m, foliage_gaps=self.foliage_gaps,
            streets=self.streets(), head_on=self.head_on, head_on_still=self.head_on_still,
            tall_mounts=self.tall_mounts, tall_mounts_mast=self.tall_mounts_mast,
            tall_mount_streets=self.tall_mount_streets, tall_mount_bodies_stay=self.tall_mount_bodies_stay,
            van_bodies=self.van_bodies, tilted_mounts=self.tilted_mounts, grass_on_its_ground=self.grass_on_its_ground,
            path_objects=self.path_objects, walkers_keep_clear=self.walkers_keep_clear,
            objects_on_the_ground=self.objects_on_the_ground, objects_off_the_path=self.objects_off_the_path,
        )  # fmt: skip

    def streets(self) -> StreetVariety | None:
        if self.low_curb_share == 0 and self.sidewalk_cross_slope == 0 and self.hedges == 0:
            return None
        return StreetVariety(self.low_curb_share, self.sidewalk_cross_slope, self.hedges, self.low_curb_heights_m)

    def mount_error(self) -> MountError | None:
        if self.mount_error_tilt_deg == 0 and self.mount_error_height_m == 0:
            return None
        return MountError(self.mount_error_tilt_deg, self.mount_error_height_m)


def refusal(stored: RunSettings, given: RunSettings) -> str | None:
    """Why a resume with `given` is refused, or None: the grid, model and stream are the run's."""
    for name, a, b in (
        ("grid", stored.preset.grid, given.preset.grid),
        ("model", stored.preset.model, given.preset.model),
        ("run_seed", stored.run_seed, given.run_seed),
        ("frames", stored.frames, given.frames),
        ("frame_stride", stored.frame_stride, given.frame_stride),
        ("distinct_worlds", stored.distinct_worlds, given.distinct_worlds),
        ("still_share", stored.still_share, given.still_share),
        ("first_world", stored.first_world, given.first_world),
        ("schedule_from", stored.schedule_from, given.schedule_from),
    ):
        if a != b:
            return f"this run was started with {name} {a}; the config asks for {b}. Start a new run under another name"
    return None


class LongRun:
    """One process's hold on a run folder."""

    def __init__(self, folder: Path, settings: RunSettings, device: torch.device):
        cfg = settings.preset
        if input_kind(cfg.model) != "pillar_stats":
            raise ValueError("cad-train run streams pillar statistics: it needs a model of arch 'cpu'")
        self.folder, self.settings, self.device = folder, settings, device
        self.model = place(build_model(cfg.grid, cfg.model), "pillar_stats", device)
        self.ema = copy.deepcopy(self.model).eval()
        for p in self.ema.parameters():
            p.requires_grad_(False)
        self.optimizer = torch.optim.AdamW(
            self.model.parameters(), lr=cfg.train.lr, weight_decay=cfg.train.weight_decay
        )
        self.counters = {"steps": 0, "samples": 0, "cursor": settings.first_world, "seconds": 0.0}
        self.soup: dict | None = None  # {"from", "count", "samples", "last", "weights"}: see add_to_soup

    # -- state -------------------------------------------------------------------------------
    def load(self) -> None:
        state = torch.load(self.folder / "state.pt", map_location=self.device, weights_only=False)
        self.model.load_state_dict(state["model"])
        self.ema.load_state_dict(state["ema"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.counters = state["counters"]
        self.soup = state.get("soup")  # states saved before soups existed have none

    def warm_start(self, source: Path) -> dict:
        """Seeds every tensor that `source` has under the same name and shape: a run folder's
        running average (for a new network that keeps an older one's stages) or a model file's
        weights (a branch of a model); what it took, for run.yaml."""
        weights, record = source_weights(source, self.model, self.device)
        mine = self.model.state_dict()
        taken = {k: v for k, v in weights.items() if k in mine and mine[k].shape == v.shape}
        if not taken:
            raise ValueError(f"warm_start: no tensor of {source} fits this run's network")
        self.model.load_state_dict(taken, strict=False)
        self.ema.load_state_dict(self.model.state_dict())
        parameters = dict(self.model.named_parameters())
        seeded = sum(p.numel() for k, p in parameters.items() if k in taken)
        return {
            **record,
            "tensors": f"{len(taken)} of {len(mine)}",
            "parameters": f"{seeded:,} of {sum(p.numel() for p in parameters.values()):,}",
        }

    def save(self) -> None:
        write_checkpoint(
            {
                "model": self.model.state_dict(),
                "ema": self.ema.state_dict(),
                "optimizer": self.optimizer.state_dict(),
                "counters": self.counters,
                "soup": self.soup,
                "version": __version__,
            },
            self.folder / "state.pt",
        )

    def add_to_soup(self) -> None:
        """At a checkpoint: the running average joins the soup, the mean of every checkpoint's
        running average since `soup_from` samples, each weighed by the samples seen since the one
        before (a checkpoint cut short by a stop counts for little). Single states swing by more
        than the scorecard's noise from one checkpoint to the next, and means of a few states held
        where each alone did not (the soups shipped at stops 41 and 46); a soup kept in the state
        goes on across sessions. Another `soup_from` (an amendment) starts a new soup."""
        start, samples = self.settings.soup_from, self.counters["samples"]
        if start is None or samples < start:
            self.soup = None
            return
        if self.soup is None or self.soup["from"] != start:
            self.soup = {"from": start, "count": 0, "samples": 0, "last": None,
                         "weights": copy.deepcopy(self.ema.state_dict())}  # fmt: skip
        weight = samples - (self.soup["last"] if self.soup["last"] is not None else start)
        if self.soup["count"] and weight <= 0:
            return
        weight = max(weight, 1)
        average_states(self.soup["weights"], self.ema.state_dict(), 1.0 - weight / (self.soup["samples"] + weight))
        self.soup.update(count=self.soup["count"] + 1, samples=self.soup["samples"] + weight, last=samples)

    def candidate(self, path: Path, weights: str = "average", extra: dict | None = None) -> Path:
        """The running average (or, `weights` "raw", the weights as they are; "soup", the soup's
        mean) as a cad-train checkpoint, for `cad-train export` and the scorecard; `extra` joins
        its data record."""
        if weights not in ("average", "raw", "soup"):
            raise ValueError(f"weights: average, raw or soup, got {weights!r}")
        c = self.counters
        if weights == "soup":
            if self.soup is None:
                raise ValueError(f"{self.folder.name} keeps no soup: set soup_from in its config (--amend) and "
                                 "train past it")  # fmt: skip
            extra = {"soup_from": self.soup["from"], "soup_last": self.soup["last"],
                     "soup_checkpoints": self.soup["count"], **(extra or {})}  # fmt: skip
        chosen = {"average": self.ema.state_dict, "raw": self.model.state_dict, "soup": lambda: self.soup["weights"]}
        write_checkpoint(
            {
                "model": chosen[weights](),
                "config": self.settings.preset.model_dump(),
                "epoch": c["samples"] // self.settings.epoch_samples,
                "best_val_mae": None,
                "data": {
                    "run": self.folder.name,
                    "samples": c["samples"],
                    "worlds": c["cursor"] - self.settings.first_world,
                    "hours": round(c["seconds"] / 3600, 2),
                    "weights": weights,
                    **(extra or {}),
                },  # fmt: skip
                "version": __version__,
            },
            path,
        )
        return path

    # -- training ----------------------------------------------------------------------------
    def step(self, batch: dict, lr: float | None = None) -> float:
        """One optimiser step at the run's schedule's rate, or at `lr` (a cooldown's)."""
        s, cfg = self.settings, self.settings.preset
        if lr is None:
            lr = cfg.train.lr * min(1.0, (self.counters["steps"] + 1) / max(s.warmup_steps, 1))
        for group in self.optimizer.param_groups:
            group["lr"] = lr
        self.model.train()
        batch = to_device(batch, self.device)
        output = run_model(self.model, batch)
        epoch = (s.schedule_from + self.counters["samples"]) / s.epoch_samples
        weight = None  # every direction alike, unless unobservable ones are to count less
        if s.unobservable_weight < 1.0:
            weight = torch.where(batch["observable"], 1.0, s.unobservable_weight)
        loss = semi_supervised_loss(
            output, batch["labels"], batch["labeled"], epoch, cfg.loss, cfg.model.head, direction_weight=weight
        )
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        self.optimizer.step()
        moving_average(self.ema, self.model, s.ema_decay)
        self.counters["steps"] += 1
        self.counters["samples"] += batch["batch_size"]
        return float(loss.item())

    @torch.no_grad()
    def validate(self, samples: list) -> dict:
        """The candidate's scores on `samples`, and as start_accuracy on the first sample of each
        world (frame 0: its history is the frame repeated, as the runtime's first cloud)."""
        grid, metrics, starts = self.settings.preset.grid, MetricAccumulator(), MetricAccumulator()
        size = self.settings.preset.train.batch_size
        self.ema.eval()
        first = {id(next(s for s in samples if s.world == w)) for w in {s.world for s in samples}}
        for start in range(0, len(samples), size):
            part = samples[start : start + size]
            chunk = [as_training_sample(s, grid) for s in part]
            batch = to_device(
                {"stats": torch.stack([c["stats"] for c in chunk]), "batch_size": len(chunk)}, self.device
            )
            depth, confidence = predict_depths(self.ema, batch, grid)
            scored = (
                depth.cpu().numpy(),
                torch.stack([c["depths"] for c in chunk]).numpy(),
                torch.stack([c["categories"] for c in chunk]).numpy(),
                None if confidence is None else confidence.cpu().numpy(),
                torch.stack([c["observable"] for c in chunk]).numpy(),
            )
            metrics.add(*scored)
            if any(id(s) in first for s in part):
                keep = np.array([id(s) in first for s in part])
                starts.add(*(None if a is None else a[keep] for a in scored))
        return metrics.summary() | {"start_accuracy": starts.summary()["total_accuracy"]}


def source_weights(source: Path, model: torch.nn.Module, device: torch.device) -> tuple[dict, dict]:
    """(weights, record) of a warm start's source: a run folder's running average, or the weights
    of a model file (a cad-train checkpoint or an export, `initial_weights`)."""
    if source.suffix != ".pt":
        if not (source / "state.pt").exists():
            raise FileNotFoundError(f"warm_start: {source} holds no run state (state.pt)")
        state = torch.load(source / "state.pt", map_location=device, weights_only=False)
        return state["ema"], {"run": source.name, "samples": int(state["counters"]["samples"])}
    return initial_weights(source, model), {"model": str(source)}


def warm_start_source(settings: RunSettings, root: Path) -> Path:
    """A run's name lives under the runs' root; a model file (*.pt) is a path from the repository."""
    name = settings.warm_start
    return Path(name) if name.endswith(".pt") else root / name


def validation_samples(settings: RunSettings) -> list:
    """The held-out worlds (the validation stream), every val_stride-th frame of each."""
    spec, samples = settings.spec(), []
    for index in range(settings.val_worlds):
        world = spec.world_samples(index, VALIDATION_STREAM)
        samples += world[:: max(settings.val_stride // settings.frame_stride, 1)]
    return samples


def _append_metrics(path: Path, row: dict) -> None:
    """One row more; a file of an older column list is rewritten with today's (its rows keep their values)."""
    rows = []
    if path.exists():
        with path.open(newline="") as f:
            rows = list(csv.DictReader(f))
    buffer = io.StringIO()
    w = csv.DictWriter(buffer, fieldnames=METRICS, extrasaction="ignore")
    w.writeheader()
    w.writerows([*rows, row])
    write_atomic(path, buffer.getvalue().encode())


# What an amended resume leaves as it was: the preset (grid, network, loss, optimiser; refusal()
# refuses another grid or network) and the stream of worlds.
IDENTITY = ("preset", "run_seed", "frames", "frame_stride", "distinct_worlds", "still_share", "warm_start",
            "warm_started", "first_world", "schedule_from")  # fmt: skip


def amend(stored: RunSettings, given: RunSettings, samples: int) -> RunSettings:
    """`stored` with the settings `given` changes beyond the run's identity, each change recorded
    with the samples seen when it took effect."""
    changes = {
        name: [getattr(stored, name), getattr(given, name)]
        for name in RunSettings.model_fields
        if name not in (*IDENTITY, "amended") and getattr(stored, name) != getattr(given, name)
    }
    if not changes:
        return stored
    record = {"samples": samples, "utc": datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ"), "changes": changes}
    values = stored.model_dump() | {k: v[1] for k, v in changes.items()}
    return RunSettings(**(values | {"amended": [*stored.amended, record]}))


def open_run(
    name: str, config: Path | None, root: Path = RUNS, amend_settings: bool = False
) -> tuple[Path, RunSettings, bool]:
    """(folder, settings, resuming). A new run needs a config; a resume refuses a different one, and
    with `amend_settings` takes the config's other settings (the loss weights, the pool, the
    augmentation), recorded in run.yaml's `amended`."""
    folder = root / name
    stored_path = folder / "run.yaml"
    given = None
    if config is not None:
        if not config.exists():
            raise FileNotFoundError(f"no run config at {config}")
        given = RunSettings(**(yaml.safe_load(config.read_text()) or {}))
    if stored_path.exists():
        stored = RunSettings(**yaml.safe_load(stored_path.read_text()))
        if given is not None and (reason := refusal(stored, given)):
            raise ValueError(f"{folder}: {reason}")
        if amend_settings:
            if given is None:
                raise ValueError("--amend needs --config: the settings to take")
            samples = int(torch.load(folder / "state.pt", weights_only=False)["counters"]["samples"]) if (
                folder / "state.pt").exists() else 0  # fmt: skip
            amended = amend(stored, given, samples)
            if amended is not stored:
                write_atomic(stored_path, yaml.safe_dump(amended.model_dump(mode="json"), sort_keys=False).encode())
                log.info("%s amended at %d samples: %s", name, samples, amended.amended[-1]["changes"])
            stored = amended
        return folder, stored, (folder / "state.pt").exists()
    if given is None:
        raise FileNotFoundError(f"{folder} holds no run yet: start it with --config (config/runs/*.yaml)")
    folder.mkdir(parents=True, exist_ok=True)
    write_atomic(stored_path, yaml.safe_dump(given.model_dump(mode="json"), sort_keys=False).encode())
    return folder, given, False


@dataclass(frozen=True)
class SessionLimits:
    """How this session trains a run; none of it is the run's state (run.yaml), so each session
    may choose its own: a GPU one day, two cores beside other work the next."""

    hours: float = 1.0  # wall time for this session, stopping at the next checkpoint after it
    device: str = "cpu"
    threads: int | None = None  # the trainer's torch threads
    world_workers: int = 1  # processes drawing and simulating worlds
    nice: int = 0  # the world workers' niceness
    max_samples: int | None = None  # stop once the run has seen this many samples in all


def train(
    name: str, config: Path | None = None, limits: SessionLimits = SessionLimits(), root: Path = RUNS,
    amend_settings: bool = False,
) -> dict:  # fmt: skip
    """Trains `name` within `limits` (or until SIGINT / SIGTERM), checkpointing every few minutes
    and at the end; returns the last metrics row."""
    folder, settings, resuming = open_run(name, config, root, amend_settings)
    if limits.threads:
        torch.set_num_threads(limits.threads)
    run = LongRun(folder, settings, resolve_device(limits.device))
    if resuming:
        run.load()
        log.info("resumed %s: %s", name, run.counters)
    elif settings.warm_start:  # again if the first start ended before its first checkpoint
        settings = settings.model_copy(update={"warm_started": run.warm_start(warm_start_source(settings, root))})
        run.settings = settings
        write_atomic(folder / "run.yaml", yaml.safe_dump(settings.model_dump(mode="json"), sort_keys=False).encode())
        log.info("%s warm-started: %s", name, settings.warm_started)
    for stale in folder.glob(".*.tmp"):  # a write cut by kill -9
        stale.unlink()
    cfg = settings.preset
    pool, producers = open_stream(run, limits)
    row: dict = {}
    with stop_on_signals() as stop:
        try:
            val = validation_samples(settings)
            log.info("%d validation samples from %d held-out worlds", len(val), settings.val_worlds)
            end = time.monotonic() + limits.hours * 3600

            def go_on(until: float) -> bool:
                enough = limits.max_samples is not None and run.counters["samples"] >= limits.max_samples
                return not stop["now"] and time.monotonic() < until and not enough

            while go_on(end):
                losses, seen, started = [], 0, time.monotonic()
                while go_on(min(started + settings.checkpoint_minutes * 60, end)):
                    batch = next_batch(pool, producers, settings)
                    if batch is None:
                        continue
                    losses.append(run.step(batch))
                    seen += cfg.train.batch_size
                elapsed = time.monotonic() - started
                run.counters["seconds"] += elapsed
                run.counters["cursor"] = producers.done_below()
                row = _metrics_row(run, settings, run.validate(val), losses, seen / max(elapsed, 1e-9), limits.device)
                run.add_to_soup()
                run.save()
                _append_metrics(folder / "metrics.csv", row)
                log.info("checkpoint: %s", row)
        finally:
            producers.close()
    return row


def open_stream(run: LongRun, limits: SessionLimits) -> tuple[SamplePool, WorldProducers]:
    """The sample pool and the world workers of a run going on from its cursor."""
    settings, cfg = run.settings, run.settings.preset
    pool = SamplePool(settings.pool, cfg.grid, cfg.model.num_history, settings.run_seed + run.counters["steps"],
                      settings.history_repeat)  # fmt: skip
    return pool, WorldProducers(settings.spec(), run.counters["cursor"], limits.world_workers, limits.nice)


def next_batch(pool: SamplePool, producers: WorldProducers, settings: RunSettings) -> dict | None:
    """Takes what the world workers have drawn into the pool, then a batch of it; None while the
    pool holds fewer than `start_pool` samples (it waits up to 5 s for a world then)."""
    pool.add(producers.take(timeout=0.0 if len(pool) >= settings.start_pool else 5.0))
    return pool.batch(settings.preset.train.batch_size) if len(pool) >= settings.start_pool else None


@contextlib.contextmanager
def stop_on_signals():
    """A flag that SIGINT and SIGTERM raise (the loop then checkpoints and stops); the previous
    handlers come back after."""
    stop = {"now": False}

    def ask_stop(signum, _frame):
        log.info("signal %d: checkpointing, then stopping", signum)
        stop["now"] = True

    previous = {s: signal.signal(s, ask_stop) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield stop
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def _metrics_row(run: LongRun, settings: RunSettings, scores: dict, losses: list, rate: float, device: str) -> dict:
    c = run.counters
    return {
        "utc": datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "hours": round(c["seconds"] / 3600, 3),
        "steps": c["steps"],
        "samples": c["samples"],
        "worlds": min(c["cursor"] - settings.first_world, settings.distinct_worlds or c["cursor"]),
        "train_loss": round(float(np.mean(losses)), 5) if losses else "",
        "samples_per_s": round(rate, 2),
        "device": device,
        "val_accuracy": round(scores["total_accuracy"], 4),
        "val_mae": round(scores["total_mae"], 4),
        "val_confidence": round(scores.get("confidence", float("nan")), 4),
        "val_observable_accuracy": round(scores.get("observable_accuracy", float("nan")), 4),
        "val_start_accuracy": round(scores.get("start_accuracy", float("nan")), 4),
    }


def curve_section(folder: Path) -> str:
    """The marked section of a document that holds a run's curve: one per run."""
    return f"run-curve-{folder.name}"


def curve_table(folder: Path) -> str:
    """metrics.csv of a run as the markdown table docs/training.md keeps, between its markers."""
    from cad_train.common.doc_sections import markers

    path = folder / "metrics.csv"
    if not path.exists():
        raise FileNotFoundError(f"{folder} has no metrics.csv yet: train it first")
    with path.open(newline="") as f:
        rows = list(csv.DictReader(f))
    begin, end = markers(curve_section(folder))
    head = ("| checkpoint (UTC) | hours | samples | distinct worlds | train loss | samples/s | device | val. accuracy "
            "| val. observable | val. at a start | val. MAE (m) |")  # fmt: skip
    lines = [begin, "", head, "|" + "---|" * 11]

    def pct(value: str | None) -> str:
        return f"{100 * float(value):.1f}%" if value else "-"

    for r in rows:
        lines.append(
            f"| {r['utc']} | {float(r['hours']):.2f} | {int(r['samples']):,} | {int(r['worlds']):,} "
            f"| {r['train_loss']} | {r['samples_per_s']} | {r['device']} | {pct(r['val_accuracy'])} "
            f"| {pct(r.get('val_observable_accuracy'))} | {pct(r.get('val_start_accuracy'))} "
            f"| {float(r['val_mae']):.2f} |"
        )
    return "\n".join([*lines, "", end])
