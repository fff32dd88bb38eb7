"""The one configuration schema of training, the model and its losses (YAML presets in config/)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal

import yaml
from pydantic import Field, model_validator

from cad_layer import GridSpec
from cad_train.common.strict import Strict


class ModelConfig(Strict):
    arch: Literal["paper", "cpu"] = Field(
        "paper", description="paper: PointNet pillars + UNet; cpu: per-pillar statistics + CPU-first net"
    )
    num_history: int = Field(4, ge=0, le=16, description="f: history frames beside the current one")
    fusion: Literal["single", "merge", "concat", "sam"] = "sam"
    head: Literal["cadloss", "classification", "regression"] = "cadloss"
    pillar_channels: int = Field(32, ge=4, description="C_p")
    pillar_hidden: int = Field(32, ge=4)
    embed_channels: int = Field(16, ge=2, description="SAM query/key width")
    unet_channels: int = Field(32, ge=4, description="first encoder stage; doubles per stage")
    deep_channels: list[Annotated[int, Field(ge=4)]] | None = Field(
        None,
        min_length=1,
        description="cpu arch: widths of the stages below half resolution (1/4, 1/8, ...); "
        "default [2, 4] x unet_channels",
    )
    deep_blocks: list[Annotated[int, Field(ge=0)]] | None = Field(
        None, min_length=1, description="cpu arch: separable blocks per deep stage; default 1 at 1/4, 2 below"
    )
    ray_context: bool = Field(
        False,
        description="cpu arch: the deepest stage adds what lies nearer the sensor along each ray (a cumulative sum)",
    )
    stem: Literal["full", "half"] = Field(
        "full",
        description="cpu arch: full keeps the current frame at full resolution (v4); half starts every frame at "
        "half resolution, each 2 x 2 block of pillars as one cell, and the head gives each cell its 4 pillars "
        "back (nothing runs at full resolution)",
    )
    intensity_scale: float = Field(1.0, gt=0, description="intensities are divided by this (255 for 8-bit sensors)")
    use_intensity: bool = Field(
        True, description="false: the intensity column is zeroed (sensors disagree on its scale; some send none)"
    )

    @model_validator(mode="after")
    def _cpu_options_need_the_cpu_arch(self) -> ModelConfig:
        given = [k for k in ("deep_channels", "deep_blocks") if getattr(self, k) is not None]
        given += ["ray_context"] if self.ray_context else []
        given += ["stem"] if self.stem != "full" else []
        if self.arch != "cpu" and given:
            raise ValueError(f"{', '.join(given)}: options of arch 'cpu', not of {self.arch!r}")
        return self


class LossConfig(Strict):
    """Paper defaults (Experiments): sigma_1 0.04, mu_1 250, sigma_2 0.1, mu_2 100, alpha 1, beta 0.01,
    sigma_g 9. lambda and b are not given in the paper."""

    alpha: float = 1.0
    beta: float = 0.01
    sigma_g: float = Field(9.0, gt=0)
    sigma_1: float = 0.04
    mu_1: float = 250.0
    sigma_2: float = 0.1
    mu_2: float = 100.0
    unlabeled_weight: float = Field(0.5, ge=0, description="lambda")
    entropy_group: int = Field(8, ge=1, description="b: radial bins summed for the entropy term")
    # The default is the mode that helped where both were measured (docs/training.md, adaptation
    # study); the paper's presets (paper.yaml, cpu.yaml) name the paper's.
    unlabeled_mode: Literal["entropy", "teacher"] = Field(
        "teacher",
        description="what unlabelled samples train: the paper's entropy and variance terms, or the border a "
        "mean teacher (an average of the model's own weights) gives with confidence >= teacher_threshold",
    )
    teacher_decay: float = Field(0.99, ge=0.0, lt=1.0, description="the teacher's weights move this slowly per step")
    teacher_threshold: float = Field(0.7, gt=0.0, lt=1.0, description="directions the teacher is surer of train")
    teacher_start: int = Field(
        1, ge=0, description="epochs of labels alone before the teacher teaches (it follows the model meanwhile)"
    )


class TrainConfig(Strict):
    epochs: int = Field(30, ge=1)
    batch_size: int = Field(4, ge=1)
    lr: float = Field(2e-3, gt=0)
    weight_decay: float = Field(1e-4, ge=0)
    workers: int = Field(2, ge=0)
    seed: int = 0
    labeled_fraction: float = Field(1.0, gt=0, le=1)
    labeled_share: float | None = Field(
        None,
        gt=0.0,
        lt=1.0,
        description="share of labelled samples in every batch, drawn with replacement (a few labelled frames among "
        "many unlabelled ones are not diluted); None: the data's own mix",
    )
    samples_per_epoch: int | None = Field(
        None,
        ge=1,
        description="draw this many samples per epoch, with replacement (a few labelled frames then "
        "train as many steps as many frames would); None: each sample once",
    )
    max_samples_per_epoch: int | None = Field(None, ge=1, description="caps an epoch (quick runs)")
    frame_stride: int = Field(1, ge=1, description="use every n-th frame as a sample")
    augment: bool = Field(
        False, description="mirror (left <-> right) and turn each training sample by whole direction bins, at random"
    )
    thin_points: float = Field(
        0.0,
        ge=0.0,
        lt=1.0,
        description="drop up to this share of each training sample's points at random (one share per sample, "
        "all its frames): sparser sensors than the data's",
    )
    min_label_confidence: float = Field(
        0.5, ge=0.0, le=1.0,
        description="an auto-label's directions less sure than this (its .confidence sidecar) do not count in the "
        "loss; hand and exact labels have no sidecar: all their directions count",
    )  # fmt: skip


class CADConfig(Strict):
    name: str = "custom"
    grid: GridSpec = GridSpec()  # the runtime's own grid type: its checks are the native core's
    model: ModelConfig = ModelConfig()
    loss: LossConfig = LossConfig()
    train: TrainConfig = TrainConfig()

    @model_validator(mode="after")
    def _divisible(self) -> CADConfig:
        if self.grid.num_radial % 8 or self.grid.num_directions % 8:
            raise ValueError("grid: num_radial and num_directions must be multiples of 8 (3 down-sampling stages)")
        return self

    @classmethod
    def load(cls, path: str | Path) -> CADConfig:
        path = Path(path)
        if not path.exists():
            raise FileNotFoundError(f"no config at {path}")
        data = yaml.safe_load(path.read_text()) or {}
        return cls(**data)

    def save(self, path: str | Path) -> None:
        Path(path).write_text(yaml.safe_dump(self.model_dump(), sort_keys=False))
