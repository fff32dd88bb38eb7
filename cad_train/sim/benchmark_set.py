"""The standard benchmark set: one YAML file lists its sequences (scenario, sensor, seed, size,
split and group), so evaluation and the paper-style tables all use the same data."""

from __future__ import annotations

import json
import logging
import shutil
from pathlib import Path

import yaml
from pydantic import Field, model_validator

from cad_train.common.strict import Strict
from cad_train.sim.generate import SequenceConfig, generate_sequence
from cad_train.sim.lidar import SensorEffects
from cad_train.sim.randomise import randomised

log = logging.getLogger(__name__)


class BenchmarkEntry(SequenceConfig):
    split: str = Field(pattern="^(train|val|test)$")
    group: str = Field("A", description="scenario group, for the semi-supervised table (paper's A / B)")
    labeled: bool = True


class BenchmarkSet(Strict):
    name: str
    sequences: list[BenchmarkEntry] = Field(min_length=1)

    @model_validator(mode="after")
    def _unique_names(self) -> BenchmarkSet:
        names = [s.sequence for s in self.sequences]
        if len(set(names)) != len(names):
            raise ValueError("benchmark set: sequence names must be unique")
        return self

    def subset(self, split: str | None = None, only: list[str] | None = None, max_frames: int | None = None):
        """The sequences of one split and / or those named, each cut to max_frames: a quick part of a set."""
        if split not in (None, "train", "val", "test"):
            raise ValueError(f"split {split!r}: train, val or test")
        unknown = sorted(set(only or ()) - {s.sequence for s in self.sequences})
        if unknown:
            raise ValueError(f"{self.name} has no sequence {', '.join(unknown)}")
        kept = [s for s in self.sequences if (split is None or s.split == split) and (not only or s.sequence in only)]
        if not kept:
            raise ValueError(f"{self.name} has no {split} sequence" + (f" among {', '.join(only)}" if only else ""))
        if max_frames is not None:
            kept = [s.model_copy(update={"frames": min(s.frames, max_frames)}) for s in kept]
        suffix = "-".join(part for part in (split, "part" if only or max_frames else None) if part)
        return BenchmarkSet(name=f"{self.name}-{suffix}" if suffix else self.name, sequences=kept)

    def with_effects(self, **flags: bool) -> BenchmarkSet:
        """The same sequences (configs and seeds) with these SensorEffects flags set in every one: a
        simulator fix switched on for a set drawn before it (the scorecard's errata)."""
        unknown = sorted(set(flags) - set(SensorEffects.model_fields))
        if unknown:
            raise ValueError(f"no sensor effect {', '.join(unknown)}")
        fixed = [s.model_copy(update={"effects": s.effects.model_copy(update=flags)}) for s in self.sequences]
        return self.model_copy(update={"sequences": fixed})


def load_benchmark_set(path: str | Path) -> BenchmarkSet:
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"no benchmark set config at {path}")
    data = yaml.safe_load(path.read_text())
    data["sequences"] = [randomised(e) if e.get("randomise") else e for e in data.get("sequences", [])]
    return BenchmarkSet(**data)


def _finished(folder: Path, config: SequenceConfig) -> bool:
    meta = folder / "cad" / "meta.json"
    if not meta.exists():
        return False
    try:  # read back as a config: one written before a field was added has that field's default
        written = SequenceConfig(**json.loads(meta.read_text()).get("config"))
    except (json.JSONDecodeError, TypeError, ValueError):
        return False
    return written == config


def generate_benchmark_set(spec: BenchmarkSet, out: str | Path, bags: bool = False) -> list[Path]:
    """Generates every sequence of the set; a call after an interrupted one keeps the sequences that
    were finished with the same config (their meta.json, written last, says so) and generates the
    rest again from scratch."""
    out = Path(out)
    paths = []
    for entry in spec.sequences:
        config = SequenceConfig(**entry.model_dump(exclude={"split", "group", "labeled"}))
        folder = out / "sequences" / entry.sequence
        bag = out / "bags" / f"{entry.sequence}.bag" if bags else None
        if _finished(folder, config) and (bag is None or bag.exists()):
            log.info("%s: finished before with this config, kept", entry.sequence)
            paths.append(folder)
            continue
        if folder.exists():  # interrupted, or another config: nothing of it may stay
            shutil.rmtree(folder)
        if bag:
            bag.parent.mkdir(parents=True, exist_ok=True)
        paths.append(generate_sequence(config, out, bag))
    (out / "benchmark.yaml").write_text(yaml.safe_dump(spec.model_dump(), sort_keys=False))
    return paths
