"""What an exported model file says about itself (its cad_model.json): written by `cad-train export`,
read and checked by the runtime, one typed record for both."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, ValidationError, field_validator, model_validator

from cad_layer import __version__
from cad_layer.decode import check_quantile
from cad_layer.grid import GridSpec
from cad_layer.ground import INPUT_FRAME
from cad_layer.pillarize import FEATURE_NAMES, STAT_NAMES, STATS_LAYOUTS

MODEL_FORMAT = "cad-model/1"
InputKind = Literal["points", "pillar_stats"]


class ModelMeta(BaseModel):
    """The network's contract with the runtime (grid, history, input, frame, head) and its provenance
    (preset, epoch, validation MAE, training data, the full training config)."""

    # Keys a later exporter adds are ignored: an older runtime still reads the contract it knows.
    model_config = ConfigDict(extra="ignore", frozen=True, arbitrary_types_allowed=True)

    format: Literal["cad-model/1"]
    version: str = "unknown"
    preset: str = "unknown"
    grid: GridSpec
    num_history: int
    input: InputKind = "points"  # files from before pillar statistics read points
    feature_names: tuple[str, ...] = ()
    stat_names: tuple[str, ...] = ()
    # How the network reads pillar statistics (cad_layer.pillar_stats's layout); files from before
    # the planar layout read channels last.
    stats_layout: Literal["channels_last", "planar"] = "channels_last"
    fusion: str = "unknown"
    head: str
    # How a ray's class distribution becomes a depth (cad_layer.decode): None is the paper's argmax
    # (and every file from before the entry); q in (0, 1) the first class where the cumulative
    # probability reaches q.
    decode_quantile: float | None = None
    intensity_scale: float = 1.0
    use_intensity: bool = True
    input_frame: str = "sensor"  # files from before the ground frame carried no entry
    epoch: int | None = None
    best_val_mae: float | None = None
    training_data: dict[str, Any] = {}
    config: dict[str, Any] = {}

    @field_validator("decode_quantile")
    @classmethod
    def _quantile(cls, value: float | None) -> float | None:
        return check_quantile(value)

    @model_validator(mode="after")
    def _quantile_needs_classes(self) -> ModelMeta:
        if self.decode_quantile is not None and self.regression:
            raise ValueError("decode_quantile: the regression head gives one depth, no distribution to take it from")
        return self

    @property
    def num_frames(self) -> int:
        return self.num_history + 1

    @property
    def regression(self) -> bool:
        return self.head == "regression"

    @classmethod
    def read(cls, text: str | bytes | dict, path: Path | str = "model") -> ModelMeta:
        """Parses and checks a file's metadata; ValueError naming `path` and what does not fit this
        runtime (another format, input, feature or statistic set, frame)."""
        try:
            raw = json.loads(text) if isinstance(text, str | bytes) else dict(text)
        except ValueError as error:  # json.JSONDecodeError included
            raise ValueError(f"{path}: its metadata is not a JSON object ({error})") from None
        if not isinstance(raw, dict):
            raise ValueError(f"{path}: its metadata is not a JSON object")
        if raw.get("format") != MODEL_FORMAT:
            raise ValueError(f"{path}: model format {raw.get('format')!r}, this runtime reads {MODEL_FORMAT!r}")
        kind = raw.get("input", "points")
        if kind not in ("points", "pillar_stats"):
            raise ValueError(f"{path}: input {kind!r} is not one this runtime ({__version__}) can feed")
        if kind == "pillar_stats" and tuple(raw.get("stat_names", ())) != STAT_NAMES:
            raise ValueError(
                f"{path}: trained on pillar statistics {raw.get('stat_names')}, the pillarizer gives "
                f"{list(STAT_NAMES)} (cad_layer {__version__})"
            )
        if kind == "points" and tuple(raw.get("feature_names", ())) != FEATURE_NAMES:
            raise ValueError(
                f"{path}: trained on features {raw.get('feature_names')}, the pillarizer gives "
                f"{list(FEATURE_NAMES)} (cad_layer {__version__})"
            )
        if raw.get("stats_layout", "channels_last") not in STATS_LAYOUTS:
            raise ValueError(
                f"{path}: statistics layout {raw.get('stats_layout')!r} is not one this runtime ({__version__}) "
                f"gives ({', '.join(STATS_LAYOUTS)})"
            )
        frame = raw.get("input_frame", "sensor")
        if frame != INPUT_FRAME:
            raise ValueError(
                f"{path}: trained on points in the {frame!r} frame; this runtime feeds the model points in the "
                f"{INPUT_FRAME!r} frame (origin on the ground below the LiDAR): retrain it with `cad-train fit`"
            )
        missing = {"grid", "num_history", "head"} - set(raw)
        if missing:
            raise ValueError(f"{path}: metadata lacks {sorted(missing)}")
        if not isinstance(raw["grid"], dict):
            raise ValueError(f"{path}: metadata grid must be a mapping, got {raw['grid']!r}")
        try:
            return cls(**{**raw, "grid": GridSpec(**raw["grid"])})
        except (TypeError, ValueError, ValidationError) as error:
            first = str(error).splitlines()[0] if not isinstance(error, ValidationError) else _first(error)
            raise ValueError(f"{path}: bad model metadata: {first}") from None

    def to_json(self) -> str:
        return json.dumps({**self.model_dump(mode="json"), "grid": self.grid.as_dict()}, indent=1)


def _first(error: ValidationError) -> str:
    e = error.errors()[0]
    return f"{'.'.join(str(p) for p in e['loc'])}: {e['msg']}"
