"""Navigation runs recorded as training sequences: what the robot's LiDAR saw while a method drove,
with the exact CAD labels of every recorded sweep, in cad-sim's KITTI layout.

Benchmark v2's egos drive along a fixed path past drops and obstacles; a navigation run drives at
them head-on, stops, turns and squeezes past (and, driven by a method that misses them, over the
edge). Recording such runs gives the model those views, with labels from the world's geometry.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from cad_layer import GridSpec
from cad_layer.ground import Mount
from cad_train.nav.loop import run
from cad_train.nav.perception import TruthPerception, make_perception
from cad_train.nav.scenarios import build_scenario
from cad_train.sim.dataset import SequenceWriter
from cad_train.sim.generate import world_meta
from cad_train.sim.randomise import HEIGHTS, ROBOT_SENSORS
from cad_train.sim.sensors import sensor_model

LABEL_GRID = GridSpec(radius=15.0, num_directions=384)  # cad-sim's label resolution


class RecordingPerception:
    """Wraps the driving method and writes every `every`-th sweep with its labels, whether or not
    the method was free to take it (a busy method skips sweeps; the sequence keeps them all)."""

    def __init__(self, inner, writer: SequenceWriter, every: int = 1):
        self.inner, self.writer, self.every = inner, writer, every
        self.name, self.num_frames = inner.name, inner.num_frames
        self.truth = TruthPerception(LABEL_GRID)
        self.seen = self.recorded = 0

    def bind(self, sim) -> None:
        self.truth.bind(sim)
        sim.observers.append(self.observe)
        if hasattr(self.inner, "bind"):
            self.inner.bind(sim)

    def observe(self, sim) -> None:
        if self.seen % self.every == 0:
            scan = sim.last_scan
            depths, categories = self.truth.truth()
            self.writer.add(self.recorded, sim.t, sim.last_pose, scan.points, scan.label, scan.object_id, depths,
                            categories)  # fmt: skip
            self.recorded += 1
        self.seen += 1

    def process(self, frames, poses, mount, pose, raster, t, vehicle):
        return self.inner.process(frames, poses, mount, pose, raster, t, vehicle)


@dataclass(frozen=True)
class Recording:
    """How a run is recorded: every `every`-th sweep; `model` for the CAD methods (default the
    shipped one); `limit_s` ends the run earlier (a timeout) than the scenario's own limit; `sensor`
    and `sensor_height` put another LiDAR on the robot (its body, and so the outcome's geometry, stay
    the SCOUT's)."""

    every: int = 1
    model: Path | None = None
    limit_s: float | None = None
    sensor: str = "vlp16"
    sensor_height: float | None = None


def record_run(scenario: str, mode: str, seed: int, method: str, out: Path, how: Recording = Recording()) -> dict:
    """One run of `method` recorded into out/sequences/<scenario>_<mode>_<method>_<seed>[_<sensor>];
    returns the run's summary with the sequence's name and frame count. Every sweep (every=1) keeps
    the history's spacing the runtime sees (the node's 10 Hz)."""
    every, model, limit_s, sensor, sensor_height = how.every, how.model, how.limit_s, how.sensor, how.sensor_height
    sensor_model(sensor)  # an unknown name stops here
    built = build_scenario(scenario, mode, seed)
    if limit_s is not None:
        built.time_limit = min(built.time_limit, limit_s)
    if sensor_height is not None:
        built.vehicle = built.vehicle.with_sensor_height(sensor_height)
    name = f"{scenario}_{mode}_{method}_{seed}" + ("" if (sensor, sensor_height) == ("vlp16", None) else f"_{sensor}")
    writer = SequenceWriter(out, name)
    recorder = RecordingPerception(make_perception(method, model), writer, every)
    result = run(built, recorder, sensor=sensor)
    if recorder.recorded == 0:
        raise RuntimeError(f"{name}: the run ended before its first sweep ({result.outcome})")
    writer.finish(_meta(built, method, every, result.summary(), sensor))
    return {**result.summary(), "sequence": name, "frames": recorder.recorded, "sensor": sensor,
            "sensor_height": built.vehicle.sensor_height}  # fmt: skip


def drawn_mount(scenario: str, mode: str, seed: int, method: str) -> tuple[str, float]:
    """A robot LiDAR and a mount height (robots' and cars' range, 0.3-2.2 m) drawn from the run's
    names: each recorded run then sees another sensor's blind ring."""
    rng = np.random.default_rng([seed, 13, zlib.crc32(f"{scenario}/{mode}/{method}".encode())])
    low, high = HEIGHTS["robot"][0], HEIGHTS["car"][1]
    return str(rng.choice(ROBOT_SENSORS)), round(float(rng.uniform(low, high)), 3)


def write_index(out: Path, summaries: list[dict], stride: int) -> Path:
    """out/benchmark.yaml: every recorded sequence as a training entry whose `stride` thins it for
    cad-train (consecutive sweeps stay the history); entries of earlier calls are kept."""
    path = Path(out) / "benchmark.yaml"
    old = yaml.safe_load(path.read_text()) if path.exists() else {}
    entries = {e["sequence"]: e for e in (old or {}).get("sequences", [])}
    for s in summaries:
        entries[s["sequence"]] = {"sequence": s["sequence"], "scenario": s["scenario"], "mode": s["mode"],
                                  "seed": s["seed"], "driver": s["method"], "outcome": s["outcome"],
                                  "sensor": s["sensor"], "sensor_height": s["sensor_height"],
                                  "frames": s["frames"], "split": "train", "stride": stride}  # fmt: skip
    index = {"name": "cad-nav-recorded", "sequences": [entries[k] for k in sorted(entries)]}
    path.write_text(yaml.safe_dump(index, sort_keys=False))
    return path


def _meta(built, method: str, every: int, summary: dict, sensor: str = "vlp16") -> dict:
    vehicle = built.vehicle
    mount = Mount(vehicle.sensor_height, source="the robot's LiDAR")
    source = {"scenario": built.name, "mode": built.mode, "seed": built.seed, "method": method, "every": every,
              "outcome": summary["outcome"]}  # fmt: skip
    meta = world_meta(built.world, sensor_model(sensor), vehicle, mount, LABEL_GRID)
    return meta | {"source": {"cad-nav": source}}
