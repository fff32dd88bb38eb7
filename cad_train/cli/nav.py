"""cad-nav: closed-loop navigation runs in cad-sim worlds, and the paper's navigation table."""

from __future__ import annotations

import json
import logging
import time
from pathlib import Path
from typing import Annotated

import typer

from cad_train.common.cli import command_app, fail, reported_errors, version_option

VersionOption = version_option("cad-nav")
app = command_app(__doc__)
ModelOption = Annotated[Path | None, typer.Option(help="Exported CAD model (.pt); default: the shipped one.")]


def _seeds(text: str) -> list[int]:
    """'0-11' or '0,3,5'."""
    try:
        if "-" in text:
            lo, hi = (int(v) for v in text.split("-", 1))
            seeds = list(range(lo, hi + 1))
        else:
            seeds = [int(v) for v in text.split(",") if v]
    except ValueError:
        raise ValueError(f"seeds: give a range like 0-11 or a list like 0,3,5, got {text!r}") from None
    if not seeds or min(seeds) < 0:
        raise ValueError(f"seeds: need at least one seed >= 0, got {text!r}")
    return seeds


def _names(text: str, known: tuple | list, what: str) -> list[str]:
    names = [v for v in text.split(",") if v]
    unknown = [n for n in names if n not in known]
    if unknown or not names:
        raise ValueError(f"unknown {what} {', '.join(unknown) or '(none)'}; known: {', '.join(known)}")
    return names


@app.callback()
def main(version: VersionOption = False) -> None:
    """Closed-loop navigation in simulated worlds: CAD against the height band, voxels and ground-fit."""
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")


@app.command(name="run")
def run_one(
    scenario: Annotated[str, typer.Option(help="driveway, sidewalk, corridor or stairhall.")] = "sidewalk",
    mode: Annotated[str, typer.Option(help="static or dynamic.")] = "dynamic",
    method: Annotated[
        str, typer.Option(help="cad, cad-grid, height-band, stvl, ground-fit, patchwork++ or truth.")
    ] = "cad",
    seed: Annotated[int, typer.Option(min=0)] = 0,
    model: ModelOption = None,
    out: Annotated[Path, typer.Option(help="Folder for the top view, the summary and the animation.")] = Path(
        "out/nav"
    ),
    animate: Annotated[bool, typer.Option(help="Also write an animated GIF of the run.")] = False,
) -> None:
    """One run: prints its outcome, writes a top view (and an animation)."""
    from cad_train.nav.loop import run
    from cad_train.nav.perception import LABELS, make_perception
    from cad_train.nav.plots import animate as write_animation
    from cad_train.nav.plots import scenario_figure
    from cad_train.nav.scenarios import build_scenario
    from cad_train.nav.terrain import Terrain

    with reported_errors():
        built = build_scenario(scenario, mode, seed)
        perception = make_perception(method, model)
    result = run(built, perception, record=animate)
    summary = result.summary()
    stem = f"{scenario}_{mode}_{method}_{seed}"
    out.mkdir(parents=True, exist_ok=True)
    (out / f"{stem}.json").write_text(json.dumps(summary, indent=1))
    terrain = Terrain.of(built.world, built.vehicle, around=built.route)
    scenario_figure(f"{scenario} seed {seed}", mode, terrain, built.route, {method: [result]}, LABELS,
                    out / f"{stem}.png")  # fmt: skip
    if animate:
        write_animation(result, terrain, built.route, out / f"{stem}.gif")
    what = f" ({summary['collision']}: {summary['collided_with']})" if summary["collision"] else ""
    typer.echo(f"{stem}: {result.outcome}{what} after {summary['time_s']} s, {summary['distance_m']} m, "
               f"{summary['speed_mps']} m/s; method {summary['compute_ms_median']} ms per frame")  # fmt: skip
    if result.outcome == "crashed":
        fail(RuntimeError(f"the run crashed: {result.error}"))
    typer.echo(f"wrote {out / stem}.json, .png{', .gif' if animate else ''}")


@app.command()
def table(
    seeds: Annotated[str, typer.Option(help="Seeds per scenario, mode and method: 0-11 or 0,3,5.")] = "0-9",
    scenarios: Annotated[str, typer.Option(help="Comma-separated.")] = "driveway,sidewalk,corridor,stairhall",
    methods: Annotated[str, typer.Option(help="Comma-separated (cad-grid too).")] = "cad,height-band,stvl,ground-fit",
    model: ModelOption = None,
    out: Annotated[Path, typer.Option(help="Run files (kept: a second call resumes).")] = Path("runs/nav"),
    results: Annotated[Path | None, typer.Option(help="Write the section into this results.md.")] = None,
    figures: Annotated[
        Path | None, typer.Option(help="Top views; default: figures/nav beside RESULTS, else OUT/figures.")
    ] = None,
    animate: Annotated[bool, typer.Option(help="Also animate CAD's first dynamic sidewalk run.")] = True,
) -> None:
    """Every run of the table (resuming from OUT), then the table, the paper's beside it, the plots."""
    from cad_train.common.progress import progress
    from cad_train.nav.loop import run
    from cad_train.nav.perception import METHODS, make_perception
    from cad_train.nav.plots import animate as write_animation
    from cad_train.nav.scenarios import LAYOUTS, build_scenario
    from cad_train.nav.table import markdown, run_all
    from cad_train.nav.terrain import Terrain
    from cad_train.reports.navigation import figures as write_figures
    from cad_train.reports.navigation import section, write_section

    with reported_errors():
        seed_list = _seeds(seeds)
        scenario_list = _names(scenarios, list(LAYOUTS), "scenario")
        method_list = _names(methods, METHODS, "method")
        for m in method_list:
            make_perception(m, model)  # a missing model stops here, before any run
    if figures is None:  # an experiment's table never overwrites the committed figures
        figures = results.parent / "figures" / "nav" if results is not None else out / "figures"
    start = time.perf_counter()
    total = len(seed_list) * len(scenario_list) * 2 * len(method_list)
    bar = progress(range(total), "cad-nav table", total=total)
    ticks = iter(bar)

    def tick(summary: dict) -> None:
        next(ticks, None)
        if summary["outcome"] == "crashed":
            typer.secho(f"crashed: {summary}", fg=typer.colors.RED, err=True)

    summaries, fresh = run_all(out, scenario_list, method_list, seed_list, model, on_run=tick)
    ran = sum(len(runs) for by_method in fresh.values() for runs in by_method.values())
    minutes = (time.perf_counter() - start) / 60
    typer.echo(markdown(summaries, scenario_list, method_list))
    paths = write_figures(out, summaries, scenario_list, method_list, figures)
    animation = None
    if animate and "cad" in method_list and "sidewalk" in scenario_list:
        built = build_scenario("sidewalk", "dynamic", seed_list[0])
        result = run(built, make_perception("cad", model), record=True)
        terrain = Terrain.of(built.world, built.vehicle, around=built.route)
        animation = write_animation(result, terrain, built.route, figures / "sidewalk_dynamic_cad.gif", every=3)
    if results is not None:
        chosen = f"--model {model} " if model else ""
        command = (f"cad-nav table --seeds {seeds} --scenarios {scenarios} --methods {methods} {chosen}"
                   f"--out {out} --results {results} --figures {figures}")  # fmt: skip
        text = section(summaries, scenario_list, method_list, seed_list, command, paths, results.parent, animation,
                       (ran, minutes))  # fmt: skip
        write_section(results, text)
        typer.echo(f"wrote the navigation section of {results}")
    typer.echo(f"{len(summaries)} runs in {out}; figures in {figures}")


@app.command()
def record(
    out: Annotated[Path, typer.Option(help="Dataset root: sequences/<scenario>_<mode>_<method>_<seed>/ go here.")],
    seeds: Annotated[str, typer.Option(help="Seeds: keep them apart from the table's (0-9).")] = "100-104",
    scenarios: Annotated[str, typer.Option(help="Comma-separated.")] = "driveway,sidewalk,corridor,stairhall",
    modes: Annotated[str, typer.Option(help="Comma-separated.")] = "static,dynamic",
    methods: Annotated[str, typer.Option(help="The drivers, comma-separated (truth: the oracle).")] = "truth",
    every: Annotated[int, typer.Option(min=1, help="Record every N-th sweep (1: the node's history).")] = 1,
    train_stride: Annotated[int, typer.Option(min=1, help="benchmark.yaml: cad-train takes every N-th frame.")] = 4,
    limit: Annotated[float | None, typer.Option(min=1.0, help="End each run after this many seconds.")] = None,
    sensor: Annotated[str, typer.Option(help="The robot's LiDAR, or `random`: a robot LiDAR and height per run.")] = (
        "vlp16"
    ),
    sensor_height: Annotated[float | None, typer.Option(min=0.1, max=3.0, help="m; default the SCOUT's 0.8.")] = None,
    model: ModelOption = None,
) -> None:
    """Navigation runs recorded as labelled training sequences (cad-sim's KITTI layout)."""
    from cad_train.common.progress import progress
    from cad_train.nav.perception import METHODS, make_perception
    from cad_train.nav.record import Recording, drawn_mount, record_run, write_index
    from cad_train.nav.scenarios import LAYOUTS, MODES
    from cad_train.sim.sensors import sensor_model

    with reported_errors():
        seed_list = _seeds(seeds)
        scenario_list, mode_list = _names(scenarios, list(LAYOUTS), "scenario"), _names(modes, MODES, "mode")
        driver_list = _names(methods, METHODS, "method")
        jobs = [(s, m, seed, d) for s in scenario_list for m in mode_list for d in driver_list for seed in seed_list]
        for d in {job[3] for job in jobs}:
            make_perception(d, model)
        if sensor != "random":
            sensor_model(sensor)
    summaries = []
    for scenario, mode, seed, method in progress(jobs, "cad-nav record", total=len(jobs)):
        lidar, height = drawn_mount(scenario, mode, seed, method) if sensor == "random" else (sensor, sensor_height)
        summary = record_run(scenario, mode, seed, method, out, Recording(every, model, limit, lidar, height))
        summaries.append(summary)
        write_index(out, summaries, train_stride)  # after each run: an interrupted call keeps its sequences
        typer.echo(f"{summary['sequence']}: {summary['frames']} frames, {summary['outcome']}")
    frames = sum(s["frames"] for s in summaries)
    typer.echo(f"{len(jobs)} sequences, {frames} frames in {out / 'sequences'}; index {out / 'benchmark.yaml'}")


@app.command(name="list")
def list_all() -> None:
    """Scenarios, modes and methods."""
    from cad_train.nav.perception import LABELS
    from cad_train.nav.scenarios import LAYOUTS, MODES

    typer.echo("scenarios: " + ", ".join(LAYOUTS))
    typer.echo("modes: " + ", ".join(MODES))
    for name, label in LABELS.items():
        typer.echo(f"method {name}: {label}")


if __name__ == "__main__":
    app()
