"""`cad-eval scorecard MODEL --against REFERENCE`: both models gate by gate, and the ship rule.

A candidate replaces the shipped model when (docs/training.md, "The ship rule"):
- it runs at the paper's grid (128 x 384, R 15 m),
- it meets the speed targets (inference of 5 frames: <= 25 ms at HDL-64E size, <= 12 ms at VLP-16),
- no gate regresses by more than that gate's noise,
- the total improves: the sum over gates of each change in units of its noise is above zero.

The gates read data that every machine can make or has: benchmark v2's and v1's test splits
(generated once into DATA by the simulator, from the same configs as `cad-sim benchmark`), the
committed real scans (tests/data/real: the three OS1-128 street frames are labelled), the
SemanticKITTI sample where ../shared has it, what tests/test_shipped_model.py asks of a robot (every
mount, a stairwell faced head-on), and a cad-nav subset (every scenario and mode, the first seeds).
A report above evaluation and navigation: it imports both.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from cad_layer import GridSpec
from cad_layer.model import CADModel
from cad_train.common.profiles import CAR
from cad_train.common.resources import config_file
from cad_train.data.kitti import find_sequences
from cad_train.data.semantickitti import first_objects
from cad_train.evaluation.facing import facing_rows
from cad_train.evaluation.mounts import MOUNT_ROWS, mount_accuracy
from cad_train.evaluation.real import crop_scan, read_scan, score_scan
from cad_train.evaluation.runner import evaluate
from cad_train.evaluation.session import dataset_selection
from cad_train.methods.registry import CADMethod
from cad_train.nav.blind_zone import blind_zone_rows
from cad_train.nav.loop import run
from cad_train.nav.perception import make_perception
from cad_train.nav.scenarios import LAYOUTS, MODES, build_scenario
from cad_train.reports.real_section import KITTI, REAL
from cad_train.reports.score_cache import TEST_SPLITS, ScoreCache, fingerprint
from cad_train.sim.benchmark_set import generate_benchmark_set, load_benchmark_set

CONFIGS = config_file(".")
PAPER_GRID = (128, 384, 15.0)
SPEED_TARGETS_MS = {"hdl64": 25.0, "vlp16": 12.0}
# The VLS-128 road's car, cropped as its user would (docs/real_sensors.md)
EGO_BOXES = {"velodyne_vls128": (3.0, 3.0, 1.2, 2.1)}


@dataclass(frozen=True)
class Gate:
    key: str
    title: str
    higher_is_better: bool
    noise: float  # in the gate's unit: a change within it is no change
    unit: str = "%"


GATES = (
    Gate("v2_total", "benchmark v2 test (its errata on): all directions", True, 0.5),
    Gate("v2_observable", "benchmark v2 test (its errata on): observable directions", True, 0.5),
    Gate("v2_worst_sensor", "benchmark v2 test (its errata on): worst sensor, observable", True, 2.0),
    Gate("v2_worst_scene", "benchmark v2 test (its errata on): worst scene, observable", True, 2.0),
    Gate("v1_total", "benchmark v1 test: all directions", True, 0.5),
    Gate("real_blocked", "real streets: most blocked within 2 m", False, 1.0),
    Gate("real_blocked_first", "real streets, first frame: most blocked within 2 m", False, 1.0),
    Gate("real_labelled", "labelled OS1-128 frames: accuracy", True, 1.0),
    Gate("real_labelled_first", "labelled OS1-128 frames as a first frame (history = the frame repeated)", True, 1.0),
    Gate("kitti_beyond", "SemanticKITTI: border > 0.5 m beyond the first object", False, 1.0),
    Gate("kitti_road", "SemanticKITTI: accuracy where the way to the first object is road", True, 2.0),
    Gate("mount_worst", "OS1-64 streets from every mount (0.3 m to a 2.2 m mast, tilted): the worst", True, 2.0),
    Gate("stairwell_5m", "VLP-16 facing a stairwell, 5 m before its edge: within 0.5 m", True, 5.0),
    Gate("stairwell_3m", "the same, 3 m before it (inside the blind ring)", True, 5.0),
    Gate("facing", "VLP-16 driving at a boom barrier's bar or a table, 3 / 2 / 1.5 m: within 0.5 m", True, 3.0),
    Gate("nav_success", "cad-nav subset: runs that reach the goal", True, 1.0, "runs"),
    Gate("nav_collisions", "cad-nav subset: collisions", False, 1.0, "runs"),
    Gate("nav_drops", "cad-nav subset: collisions with a drop (negative obstacle)", False, 1.0, "runs"),
    Gate("ms_hdl64", "inference ms, 5 frames of HDL-64E (median)", False, 2.0, "ms"),
    Gate("ms_vlp16", "inference ms, 5 frames of VLP-16 (median)", False, 1.0, "ms"),
)
# shown, not gates; v2 as first drawn: what its errata change (V2_ERRATA)
REPORTED = ("kitti_semantic", "v2_observable_share", "v2_as_drawn_total", "v2_as_drawn_observable",
            "v2_as_drawn_worst_scene")  # fmt: skip


# Benchmark v2's test split as the gates score it: its configs and seeds, drawn with the simulator
# fixes found since it was drawn (its errata: docs/training.md, "The ship rule"). Each is a
# SensorEffects flag that draws no random numbers of its own, so a sequence it does not touch keeps
# its bytes. As first drawn, the split is scored too and reported beside the gates.
V2_ERRATA = {"grass_on_its_ground": True}  # stop 46: blades floated over the trail's ditches


def test_split(config: Path, out: Path, errata: dict[str, bool] | None = None) -> Path:
    """The test split of a benchmark config (with `errata` switched on in every sequence), generated
    into `out` once (kept while its configs match)."""
    spec = load_benchmark_set(config).subset(split="test")
    generate_benchmark_set(spec.with_effects(**errata) if errata else spec, out)
    return out


@dataclass(frozen=True)
class TestSplits:
    """The benchmark test splits the scorecard scores, each generated once into its folder."""

    v2: Path  # v2 with its errata: the v2 gates
    v2_as_drawn: Path  # v2 as first drawn: reported only
    v1: Path

    __test__ = False  # not a pytest class

    @classmethod
    def generate(cls, data: Path) -> TestSplits:
        v2, v1 = CONFIGS / TEST_SPLITS["v2"], CONFIGS / TEST_SPLITS["v1"]
        return cls(test_split(v2, data / "v2_test_errata", V2_ERRATA), test_split(v2, data / "v2_test"),
                   test_split(v1, data / "v1_test"))  # fmt: skip


def _pct(value: float) -> float:
    return 100.0 * float(value)


def _v2_rows(method: CADMethod, folder: Path, prefix: str) -> dict[str, float]:
    result = evaluate(method, dataset_selection(folder, "test", None, 1))
    groups = result.breakdown
    worst = {
        kind: min(
            _pct(g.get("observable_accuracy", g["total_accuracy"])) for k, g in groups.items() if k.startswith(kind)
        )
        for kind in ("sensor", "scenario")
    }
    return {
        f"{prefix}_total": _pct(result.scores["total_accuracy"]),
        f"{prefix}_observable": _pct(result.scores["observable_accuracy"]),
        f"{prefix}_observable_share": _pct(result.scores["observable_share"]),
        f"{prefix}_worst_sensor": worst["sensor"],
        f"{prefix}_worst_scene": worst["scenario"],
    }


def v1_gate(method: CADMethod, v1: Path) -> dict[str, float]:
    """Benchmark v1's test split (generated into `v1`), all directions."""
    return {"v1_total": _pct(evaluate(method, dataset_selection(v1, "test", None, 1)).scores["total_accuracy"])}


def benchmark_gates(method: CADMethod, splits: TestSplits) -> dict[str, float]:
    return {
        **_v2_rows(method, splits.v2, "v2"),
        **{k: v for k, v in _v2_rows(method, splits.v2_as_drawn, "v2_as_drawn").items() if k in REPORTED},
        **v1_gate(method, splits.v1),
    }


def real_gates(method: CADMethod, real: Path = REAL) -> dict[str, float]:
    """The most blocked of the real streets, with history and in the first frame (history = the
    frame repeated), and the accuracy on the labelled frames."""
    blocked, first, accuracy, accuracy_first = [], [], [], []
    for folder in sorted(p for p in real.iterdir() if p.is_dir()):
        scans = sorted(folder.glob("*.bin"))
        for k, path in enumerate(scans):
            scan = crop_scan(read_scan(path, method.num_frames - 1), EGO_BOXES.get(folder.name))
            row = score_scan(method, scan)
            if k == len(scans) - 1:  # the newest scan, with its history
                blocked.append(row["blocked_2m"])
            if k == 0:  # the first frame: no history yet
                first.append(row["blocked_2m"])
            if "accuracy" in row:
                accuracy.append(row["accuracy"])
                # as the node's first cloud: a model that sees through everything without history
                # blocks nothing within 2 m, which the gates above would call a gain
                n = len(scan.frames)
                alone = replace(scan, frames=[scan.frames[0]] * n, poses=[scan.poses[0]] * n)
                accuracy_first.append(score_scan(method, alone)["accuracy"])
    return {
        "real_blocked": _pct(max(blocked)),
        "real_blocked_first": _pct(max(first)),
        **({"real_labelled": _pct(np.mean(accuracy))} if accuracy else {}),
        **({"real_labelled_first": _pct(np.mean(accuracy_first))} if accuracy_first else {}),
    }


def kitti_gates(method: CADMethod, scan_path: Path = KITTI) -> dict[str, float]:
    """The SemanticKITTI sample read geometrically (the first physical object per direction), and the
    semantic road-border labels' accuracy, reported only (a UGV drives over flush curbs)."""
    if not scan_path.exists():
        return {}
    scan = read_scan(scan_path, method.num_frames - 1, 1.73)
    row = score_scan(method, scan)
    depths = row["depths"]
    classes = (np.fromfile(scan_path.with_suffix(".label"), "<u4") & 0xFFFF).astype(np.int64)
    vehicle = CAR.with_sensor_height(1.73)
    grid = GridSpec(radius=method.radius, num_radial=8, num_directions=len(depths))
    first, road = first_objects(scan.frames[0][:, :3].astype(np.float64), classes, grid, vehicle)
    ahead = first < method.radius
    out = {"kitti_beyond": _pct(((depths > first + 0.5) & ahead).sum() / max(ahead.sum(), 1))}
    if road.any():
        out["kitti_road"] = _pct((np.abs(depths - first)[road] <= 0.5).mean())
    if "accuracy" in row:
        out["kitti_semantic"] = _pct(row["accuracy"])
    return out


# Streets for the mount rows: one model's row differs by up to 18 points from one street to another
# (2.2 m: 39-57%), as a curb inside a tall mount's blind ring is guessed or not; the gate takes each
# row's mean over these four (docs/training.md, stop 39).
MOUNT_SEEDS = (999, 998, 997, 996)
# The stairwell's scans for each of these noise seeds: on one seed the shipped model read 83-91% from
# 5 m (mean 86.6%, sd 3.1 over eight), its neighbouring directions flipping together at the
# tolerance's edge; the gate takes the mean (docs/training.md, stop 44).
STAIRWELL_SEEDS = tuple(range(8))


def robot_gates(model: CADModel, seeds: tuple[int, ...] = MOUNT_SEEDS) -> dict[str, float]:
    """The worst of the mount rows, each the mean over `seeds` streets (cad_train.evaluation.mounts),
    the stairwell faced head-on by a still robot (cad_train.nav.blind_zone): what
    tests/test_shipped_model.py asks of a shipped model; and thin objects a robot drives at
    (cad_train.evaluation.facing), the mean of their rows."""
    rows = [np.mean([mount_accuracy(model, row, seed=seed) for seed in seeds]) for row in MOUNT_ROWS]
    facing = np.mean([row.within for row in facing_rows(model)])
    return {"mount_worst": _pct(min(rows)), **stairwell_gates(model), "facing": _pct(facing)}


def stairwell_gates(model: CADModel, distances: tuple[float, ...] = (5.0, 3.0)) -> dict[str, float]:
    """The stairwell faced head-on by a still robot from each of `distances` (5 and 3 m), the means
    over STAIRWELL_SEEDS."""
    rows = blind_zone_rows(model, distances=distances, seeds=STAIRWELL_SEEDS)
    return {f"stairwell_{distance:g}m": _pct(row.within) for distance, row in zip(distances, rows, strict=True)}


def speed_gates(models: dict[str, CADModel], v2: Path, repeats: int = 15) -> dict[str, dict[str, float]]:
    """Median ms of `infer` on 5 consecutive simulated frames of each sensor (v2 test sequences), for
    each model of `models`, timed in turns in this process: a round times every model once, so a
    machine that slows down for a minute slows them all (the same network took 12.2 ms, then 15.1 ms,
    when the two were timed minutes apart)."""
    out: dict[str, dict[str, float]] = {name: {} for name in models}
    for key, sequence_name in (("ms_hdl64", "test_street_hdl64"), ("ms_vlp16", "test_street_vlp16")):
        (sequence,) = find_sequences(v2 / "sequences" / sequence_name)
        frames, poses = [sequence.scan(i) for i in range(4, -1, -1)], [sequence.poses[i] for i in range(4, -1, -1)]
        times: dict[str, list[float]] = {name: [] for name in models}
        for model in models.values():
            model.infer(frames, poses, sequence.mount)  # warm-up
        for _ in range(repeats):
            for name, model in models.items():
                start = time.perf_counter()
                model.infer(frames, poses, sequence.mount)
                times[name].append(1e3 * (time.perf_counter() - start))
        for name in models:
            out[name][key] = float(np.median(times[name]))
    return out


# The costmap's delay in the navigation gates: the node's p95 target at 10 Hz. With each model's
# measured compute time instead, the same weights scored 11 / 4 and 9 / 5 (successes / collisions)
# minutes apart on the shared 2 cores (docs/training.md, stop 38); the speed gates time the model.
NAV_LATENCY_S = 0.08


def nav_gates(model_path: Path, seeds: int) -> dict[str, float]:
    """The model through cad-nav's ObstacleLayer and planner: every scenario and mode, seeds
    0..seeds-1, each costmap NAV_LATENCY_S late."""
    if seeds == 0:
        return {}
    outcomes = []
    for scenario in LAYOUTS:
        for mode in MODES:
            for seed in range(seeds):
                built = build_scenario(scenario, mode, seed)
                outcomes.append(run(built, make_perception("cad", model_path), latency_s=NAV_LATENCY_S))
    return {
        "nav_success": float(sum(r.outcome == "success" for r in outcomes)),
        "nav_collisions": float(sum(r.outcome == "collision" for r in outcomes)),
        "nav_drops": float(sum(r.outcome == "collision" and r.contact.kind == "negative" for r in outcomes)),
        "nav_runs": float(len(outcomes)),
    }


def quality_scores(
    model_path: Path, splits: TestSplits, real: Path = REAL, kitti: Path = KITTI, nav_seeds: int = 2
) -> dict[str, float]:
    """Every gate but speed: what a model file scores whatever the machine's load."""
    method = CADMethod(model_path)
    return {
        **benchmark_gates(method, splits),
        **real_gates(method, real),
        **kitti_gates(method, kitti),
        **robot_gates(method.model),
        **nav_gates(model_path, nav_seeds),
    }


def score_pair(
    candidate: Path, reference: Path, splits: TestSplits, nav_seeds: int = 2, cache_folder: Path | None = None,
    real: Path = REAL, kitti: Path = KITTI,
) -> tuple[dict[Path, dict[str, float]], list[Path]]:  # fmt: skip
    """Both models' gates: the quality scores from `cache_folder` where a model file was scored with
    the same code and inputs, else scored and kept there; speed always timed anew, in turns. Returns
    the scores per model and the models whose quality scores came from the cache."""
    options = {"nav_seeds": nav_seeds, "real": str(real), "kitti": str(kitti)}
    cache = None
    if cache_folder is not None:
        cache = ScoreCache(cache_folder, fingerprint([real, kitti, kitti.with_suffix(".label")], options))
    scores, cached = {}, []
    for path in dict.fromkeys((candidate, reference)):
        kept = cache.get(path) if cache else None
        if kept is not None:
            cached.append(path)
        else:
            kept = quality_scores(path, splits, real, kitti, nav_seeds)
            if cache:
                cache.put(path, kept)
        scores[path] = dict(kept)
    models = {path: CADModel.load(path) for path in scores}
    for path, timed in speed_gates(models, splits.v2).items():
        scores[path].update(timed)
    return scores, cached


def ship_verdict(candidate: dict, reference: dict, grid: tuple[int, int, float]) -> dict:
    """Each gate's change in noise units, and whether the candidate replaces the reference."""
    changes, regressions = {}, []
    for gate in GATES:
        if gate.key not in candidate or gate.key not in reference:
            continue
        delta = candidate[gate.key] - reference[gate.key]
        units = (delta if gate.higher_is_better else -delta) / gate.noise
        changes[gate.key] = units
        if units < -1.0:
            regressions.append(gate.key)
    slow = [k for k, target in SPEED_TARGETS_MS.items() if candidate.get(f"ms_{k}", float("inf")) > target]
    total = float(sum(changes.values()))
    reasons = []
    if grid != PAPER_GRID:
        reasons.append(f"grid {grid[0]} x {grid[1]} (R {grid[2]:g} m), not the paper's 128 x 384")
    if slow:
        reasons.append("slower than the speed target: " + ", ".join(slow))
    if regressions:
        reasons.append("regresses beyond its noise: " + ", ".join(regressions))
    if total <= 0:
        reasons.append(f"the total does not improve ({total:+.1f} noise units)")
    return {"changes": changes, "total": total, "ship": not reasons, "reasons": reasons}


def format_cell(value: float | None, unit: str) -> str:
    if value is None:
        return "-"
    return f"{value:.0f}" if unit == "runs" else f"{value:.1f}{'%' if unit == '%' else ''}"


def table(candidate: dict, reference: dict, names: tuple[str, str]) -> str:
    lines = [f"| gate | {names[0]} | {names[1]} | noise | change (noise units) |", "|---|---|---|---|---|"]
    for gate in GATES:
        a, b = candidate.get(gate.key), reference.get(gate.key)
        change = "-"
        if a is not None and b is not None:
            change = f"{((a - b) if gate.higher_is_better else (b - a)) / gate.noise:+.1f}"
        arrow = "higher" if gate.higher_is_better else "lower"
        lines.append(
            f"| {gate.title} ({arrow} is better) | {format_cell(a, gate.unit)} | {format_cell(b, gate.unit)} "
            f"| {gate.noise:g} | {change} |"
        )
    for key in REPORTED:
        a, b = candidate.get(key), reference.get(key)
        if a is not None or b is not None:
            title = key.replace("_", " ")
            lines.append(f"| {title} (reported only) | {format_cell(a, '%')} | {format_cell(b, '%')} | | |")
    return "\n".join(lines)
