"""One cad-eval run: which frames, which methods, and what gets printed and written."""

from __future__ import annotations

import json
import logging
from dataclasses import asdict
from pathlib import Path

import typer
import yaml

from cad_layer import GridSpec
from cad_train.common.profiles import UGV, VehicleProfile
from cad_train.data.bags import bag_to_sequence
from cad_train.data.kitti import Sequence, find_sequences
from cad_train.evaluation import plots as plotting
from cad_train.evaluation.real import REAL_GRID
from cad_train.evaluation.runner import EvalResult, evaluate
from cad_train.evaluation.tables import breakdown_table, comparison_table
from cad_train.methods.registry import load_baseline_params, methods_on_one_grid

log = logging.getLogger(__name__)
Selection = list[tuple[Sequence, list[int]]]


def check_sequence(seq: Sequence) -> None:
    """Poses for every scan, and no label without its scan."""
    seq.poses  # noqa: B018  (raises with the reason when poses are missing or short)
    labels = {p.stem for p in (seq.path / "cad").glob("*.data")}
    orphans = labels - {p.stem for p in seq.scans}
    if orphans:
        raise ValueError(
            f"{seq.path}: {len(orphans)} label files have no scan (e.g. cad/{min(orphans)}.data); "
            f"{len(seq.scans)} scans, {len(labels)} labels"
        )


def dataset_selection(
    root: Path, split: str | None, group: str | None, stride: int, sensor_height: float | None = None
) -> Selection:
    sequences = find_sequences(root, sensor_height)
    bench = root / "benchmark.yaml"
    if bench.exists():
        entries = {s["sequence"]: s for s in yaml.safe_load(bench.read_text())["sequences"]}
        split = split or "test"
        sequences = [
            s
            for s in sequences
            if entries.get(s.name, {}).get("split") == split
            and entries[s.name].get("labeled", True)
            and (group is None or entries[s.name].get("group") == group)
        ]
    elif split or group:
        raise ValueError(f"{root}: --split/--group need a benchmark.yaml (cad-sim benchmark)")
    if not sequences:
        raise ValueError(f"{root}: no sequences match split {split!r}" + (f", group {group!r}" if group else ""))
    for seq in sequences:
        check_sequence(seq)
        seq.model_frame  # noqa: B018  (raises now, naming the sequence, when no sensor height is known)
    return [(s, list(range(0, len(s), stride))) for s in sequences]


def bag_selection(
    bag: Path,
    work: Path,
    points_topic: str | None,
    truth_topic: str,
    labels: Path | None,
    odom_frame: str,
    vehicle: VehicleProfile = UGV,
    radius: float | None = None,
    sensor_height: float | None = None,
) -> Selection:
    """The bag as a KITTI-style sequence; R from the ground-truth scans' range_max unless given."""
    if not bag.is_file():
        raise FileNotFoundError(f"no bag at {bag}")
    target = work / bag.stem
    bag_to_sequence(bag, target, points_topic, odom_frame, truth_topic=None if labels else truth_topic)
    meta = json.loads((target / "cad" / "meta.json").read_text()) if (target / "cad" / "meta.json").exists() else {}
    meta["vehicle"] = vehicle.model_dump()
    if radius is not None:
        meta["grid"] = {**meta.get("grid", {}), "radius": radius}
    (target / "cad").mkdir(exist_ok=True)
    (target / "cad" / "meta.json").write_text(json.dumps(meta, indent=1))
    seq = Sequence(target, sensor_height)
    if labels is not None:
        files = sorted(labels.glob("*.data"))
        if len(files) != len(seq):
            raise ValueError(f"{labels}: {len(files)} label files for {len(seq)} clouds with a pose")
        (target / "cad").mkdir(exist_ok=True)
        for scan, label in zip(seq.scans, files, strict=True):
            (target / "cad" / f"{scan.stem}.data").write_bytes(label.read_bytes())
    scored = sum(seq.has_label(i) for i in range(len(seq)))
    if scored == 0:
        log.warning("%s: no cloud has ground truth (%s); predicting only", bag, labels or truth_topic)
    return [(seq, list(range(len(seq))))]


def _default_grid(selection: Selection) -> GridSpec:
    """The labels' directions and R, for baselines scored without a model."""
    for seq, frames in selection:
        for i in frames:
            if seq.has_label(i):
                radius = float(seq.meta.get("grid", {}).get("radius", 15.0))
                return GridSpec(radius=radius, num_directions=len(seq.depths(i)))
    return GridSpec(radius=15.0, num_directions=384)


def score_methods(
    specs: list[str],
    selection: Selection,
    save_predictions: Path | None = None,
    baseline_params: Path | None = None,
    directions: int | None = None,
    device: str = "cpu",
    keep_records: bool = False,
) -> list[EvalResult]:
    params = load_baseline_params(baseline_params)
    methods = methods_on_one_grid(specs, params, _default_grid(selection), directions, device)
    results = []
    for method in methods:
        save = save_predictions / method.name if save_predictions else None
        results.append(evaluate(method, selection, save, keep_records))
    return results


def run_methods(
    specs, selection: Selection, json_out, plots, save_predictions, baseline_params, directions, device
) -> list[EvalResult]:
    """Score, print the table, write the JSON and the plots."""
    results = score_methods(specs, selection, save_predictions, baseline_params, directions, device, plots is not None)
    rows = [r.as_dict() for r in results]
    frames = sum(len(f) for _, f in selection)
    typer.echo(f"{frames} frames of {len(selection)} sequence(s); scored: {rows[0].get('frames', 0)}")
    typer.echo(comparison_table(rows))
    breakdown = breakdown_table(results)
    if breakdown:
        typer.echo("\nBy sensor and scenario (total accuracy %, MAE m):\n" + breakdown)
    if json_out:
        json_out.parent.mkdir(parents=True, exist_ok=True)
        for row, result in zip(rows, results, strict=True):
            row["breakdown"] = result.breakdown
        json_out.write_text(json.dumps({"frames": frames, "methods": rows}, indent=1) + "\n")
        typer.echo(f"wrote {json_out}")
    if plots and rows[0].get("frames", 0):
        for path in write_plots(results, selection, plots):
            typer.echo(f"wrote {path}")
    return results


def write_plots(results: list[EvalResult], selection: Selection, folder: Path) -> list[Path]:
    sequences = {seq.name: seq for seq, _ in selection}
    first = results[0].records[len(results[0].records) // 2]
    seq_name, stem = first.key.split("/")
    seq = sequences[seq_name]
    points = seq.scan([p.stem for p in seq.scans].index(stem))
    radius = results[0].radius
    return [
        plotting.accuracy_by_category(results, folder / "accuracy_by_category.png"),
        plotting.frame_top_view(results, points, folder / "frame_top_view.png", radius),
        plotting.error_by_range(results, folder / "error_by_range.png", radius),
    ]


def run_real(
    scans: list[Path],
    specs: list[str],
    sensor_height: float | None,
    plots: Path | None,
    json_out: Path | None,
    baseline_params: Path | None,
    ego_box: tuple[float, float, float, float] | None = None,
) -> list[dict]:
    from cad_layer.mount_check import fit_ground
    from cad_train.evaluation.real import crop_scan, read_scan, score_scan, top_view

    # A folder stands for its newest scan, so that the ones before it are its history.
    files = [p for s in scans for p in (sorted(s.glob("*.bin"))[-1:] if s.is_dir() else [s])]
    if not files:
        raise ValueError("no scans given (.bin files, or folders of them)")
    for path in files:
        if path.suffix != ".bin":
            raise ValueError(f"{path}: not a .bin scan (float32 x y z intensity) nor a folder of them")
    methods = methods_on_one_grid(specs, load_baseline_params(baseline_params), REAL_GRID)
    table = []
    for path in files:
        scan = crop_scan(read_scan(path, max(m.num_frames for m in methods) - 1, sensor_height), ego_box)
        rows = {m.name: score_scan(m, scan) for m in methods}
        fit = fit_ground(scan.frames[0], scan.mount)  # what the node would warn about (docs/ros.md)
        for name, row in rows.items():
            entry = {"scan": scan.name, "method": name, "sensor_height": scan.mount.height}
            if fit is not None:
                entry["ground_fit"] = asdict(fit)
            entry |= {k: v for k, v in row.items() if k != "depths"}
            table.append(entry)
            acc = f"  accuracy {100 * row['accuracy']:5.1f}%" if "accuracy" in row else ""
            typer.echo(f"{scan.name:28s} {name:20s} blocked < 2 m {100 * row['blocked_2m']:5.1f}%{acc}")
        if fit is None:
            typer.echo("  mount check: too little ground seen 3-15 m out to fit")
        else:
            advice = f": the mount looks off (levelled: {fit.levelled(scan.mount)})" if fit.is_off() else ""
            typer.echo(f"  mount check: {fit}{advice}")
        if plots is not None:
            typer.echo(f"  top view: {top_view(scan, rows, plots / f'real_{scan.name}.png')}")
    if json_out is not None:
        json_out.write_text(json.dumps(table, indent=1) + "\n")
    return table
