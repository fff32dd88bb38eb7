"""cad-eval: score exported CAD models and the geometric baselines, side by side."""

from __future__ import annotations

import json
import logging
import tempfile
from pathlib import Path
from typing import Annotated

import typer

from cad_train.common.cli import EgoBoxOption, command_app, parse_ego_box, reported_errors, version_option
from cad_train.common.resources import config_file

VersionOption = version_option("cad-eval")
app = command_app(__doc__)
STUDY_PRESET = config_file("cpu.yaml")  # the installed copy, or the repository's config/

MethodOption = Annotated[
    list[str],
    typer.Option(help="An exported model (.pt), height-band, height-band-merged or ground-fit; repeatable."),
]
JsonOption = Annotated[Path | None, typer.Option("--json", help="Write the scores as JSON here.")]
PlotsOption = Annotated[Path | None, typer.Option(help="Write PNG plots into this folder.")]
SaveOption = Annotated[Path | None, typer.Option(help="Write each prediction as <seq>/<frame>.data here.")]
ParamsOption = Annotated[Path | None, typer.Option(help="Baseline parameters (JSON from `cad-eval tune`).")]
HeightOption = Annotated[
    float | None,
    typer.Option(help="m of the LiDAR above the ground; overrides the dataset's (sensor.yaml, meta.json, tf)."),
]
DirectionsOption = Annotated[
    int | None, typer.Option(help="Directions for the baselines; default: the first model's, else the labels'.")
]


@app.callback()
def main(version: VersionOption = False) -> None:
    """Evaluation of CAD models and baselines (accuracy, MAE, Worst-K, IHD, confidence, latency)."""
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")


@app.command()
def dataset(
    data: Annotated[Path, typer.Argument(help="KITTI-layout root (sequences/) or one sequence folder.")],
    method: MethodOption,
    split: Annotated[str | None, typer.Option(help="benchmark.yaml split; default test when there is one.")] = None,
    group: Annotated[str | None, typer.Option(help="Only this benchmark.yaml group.")] = None,
    stride: Annotated[int, typer.Option(min=1, help="Score every n-th frame.")] = 1,
    json_out: JsonOption = None,
    plots: PlotsOption = None,
    save_predictions: SaveOption = None,
    baseline_params: ParamsOption = None,
    directions: DirectionsOption = None,
    sensor_height: HeightOption = None,
    device: Annotated[str, typer.Option(help="cpu or cuda, for models.")] = "cpu",
) -> None:
    """Score methods on a dataset's frames (labelled ones are scored, all are predicted)."""
    from cad_train.evaluation.session import dataset_selection, run_methods

    with reported_errors():
        selection = dataset_selection(data, split, group, stride, sensor_height)
        run_methods(method, selection, json_out, plots, save_predictions, baseline_params, directions, device)


@app.command()
def bag(
    bag_file: Annotated[Path, typer.Argument(metavar="BAG", help="ROS 1 bag with PointCloud2 and /tf.")],
    method: MethodOption,
    points_topic: Annotated[str | None, typer.Option(help="PointCloud2 topic; default: the only one.")] = None,
    truth_topic: Annotated[str, typer.Option(help="Ground-truth LaserScan topic (as cad-sim writes).")] = (
        "/cad/ground_truth"
    ),
    labels: Annotated[Path | None, typer.Option(help="Label folder (<frame>.data by cloud order) instead.")] = None,
    odom_frame: Annotated[str, typer.Option(help="Fixed frame that places the history clouds.")] = "odom",
    vehicle: Annotated[str, typer.Option(help="Vehicle profile (vehicle and step height).")] = "ugv",
    radius: Annotated[float | None, typer.Option(help="R (m); default: the ground truth's range_max.")] = None,
    json_out: JsonOption = None,
    plots: PlotsOption = None,
    save_predictions: SaveOption = None,
    baseline_params: ParamsOption = None,
    directions: DirectionsOption = None,
    sensor_height: HeightOption = None,
    device: Annotated[str, typer.Option(help="cpu or cuda, for models.")] = "cpu",
) -> None:
    """Score methods on a ROS 1 bag: clouds placed with /tf, ground truth from a LaserScan topic. The
    LiDAR's height and tilt come from tf base_footprint <- cloud frame, or --sensor-height."""
    from cad_train.common.profiles import vehicle_profile
    from cad_train.evaluation.session import bag_selection, run_methods

    with reported_errors():
        with tempfile.TemporaryDirectory(prefix="cad-eval-") as tmp:
            profile = vehicle_profile(vehicle)
            selection = bag_selection(
                bag_file, Path(tmp), points_topic, truth_topic, labels, odom_frame, profile, radius, sensor_height
            )
            run_methods(method, selection, json_out, plots, save_predictions, baseline_params, directions, device)


@app.command()
def real(
    scans: Annotated[
        list[Path],
        typer.Argument(help="Real scans (.bin, float32 x y z i), or folders of them (with sensor.yaml, poses.txt)."),
    ],
    method: MethodOption,
    sensor_height: HeightOption = None,
    ego_box: EgoBoxOption = None,
    plots: PlotsOption = None,
    json_out: JsonOption = None,
    baseline_params: ParamsOption = None,
) -> None:
    """Real scans: the share of directions blocked within 2 m, the accuracy where a SemanticKITTI .label
    lies beside the scan, and top views with every method's border. Heights from sensor.yaml beside
    the scans or --sensor-height; history frames from poses.txt."""
    from cad_train.evaluation.session import run_real

    with reported_errors():
        box = parse_ego_box(ego_box)
        run_real(scans, method, sensor_height, plots, json_out, baseline_params, box)


@app.command("report-real")
def report_real(
    v2: Annotated[Path, typer.Option(help="Benchmark v2 (cad-sim benchmark --config config/benchmark_v2.yaml).")],
    out: Annotated[
        Path, typer.Option(help="The results file whose real-sensor section is rewritten (docs/results.md).")
    ],
    v1: Annotated[Path | None, typer.Option(help="Benchmark v1, to score the model there too.")] = None,
    model: Annotated[Path | None, typer.Option(help="The model; default: the shipped one.")] = None,
) -> None:
    """Rewrite the real-sensor section of a results file (--out docs/results.md): real scans with top
    views, benchmark v2 by sensor and scene, and v1."""
    from cad_train.reports.real_section import write_real_section

    with reported_errors():
        typer.echo(f"wrote {write_real_section(model, v2, v1, out)}")


@app.command()
def tune(
    data: Annotated[Path, typer.Argument(help="cad-sim benchmark set (with benchmark.yaml).")],
    out: Annotated[Path, typer.Option(help="JSON file of the chosen parameters.")] = Path("baseline_params.json"),
    stride: Annotated[int, typer.Option(min=1, help="Use every n-th training frame.")] = 10,
    directions: Annotated[int, typer.Option(help="Directions (the models' N_phi).")] = 192,
    radius: Annotated[float, typer.Option(help="R (m).")] = 15.0,
) -> None:
    """Choose each baseline's parameters on the training split."""
    from cad_layer import GridSpec
    from cad_train.evaluation.session import dataset_selection
    from cad_train.evaluation.tune import tune as run_tune

    with reported_errors():
        grid = GridSpec(radius=radius, num_directions=directions)
        best, tried = run_tune(dataset_selection(data, "train", None, stride), grid)
    out.write_text(json.dumps(best, indent=1) + "\n")
    out.with_suffix(".candidates.json").write_text(json.dumps(tried, indent=1) + "\n")
    typer.echo(json.dumps(best, indent=1))
    typer.echo(f"wrote {out}")


@app.command()
def report(
    data: Annotated[Path, typer.Argument(help="cad-sim benchmark set (cad-sim benchmark --out DIR).")],
    out: Annotated[
        Path | None, typer.Option(help="The report to write; default WORK/results.md (docs/results.md to update it).")
    ] = None,
    work: Annotated[Path, typer.Option(help="Study models, runs and scores (reused when they match).")] = Path(
        "out/results"
    ),
    model: Annotated[Path | None, typer.Option(help="The model of the main table; default: the shipped one.")] = None,
    config: Annotated[Path, typer.Option(help="Preset the study models derive from.")] = STUDY_PRESET,
    epochs: Annotated[int, typer.Option(min=1, help="Epochs of each study model.")] = 8,
    max_samples: Annotated[int, typer.Option(min=1, help="Training samples of each ablation model.")] = 240,
    labeled_fraction: Annotated[float, typer.Option(help="Labelled share in the semi-supervised study.")] = 0.25,
    device: Annotated[str, typer.Option(help="cpu or cuda, for training and models.")] = "cpu",
) -> None:
    """Write the results report (docs/results.md with --out docs/results.md): CAD vs baselines, the
    ablation and the semi-supervised study."""
    from cad_train.reports.results import StudyBudget, write_report

    with reported_errors():
        budget = StudyBudget(config, epochs, max_samples, labeled_fraction)
        path = write_report(data, out or work / "results.md", work, model, budget, device)
    typer.echo(f"wrote {path}")


@app.command()
def screen(
    models: Annotated[list[Path], typer.Argument(help="Exported candidates (.pt).")],
    against: Annotated[Path | None, typer.Option(help="The reference; default the shipped model.")] = None,
    data: Annotated[
        Path, typer.Option(help="Where v1's test split and v2's VLS-128 street are generated once and kept.")
    ] = Path("data/scorecard"),
) -> None:
    """The scorecard's quick gates (v1, v2's VLS-128 street, the stairwell from 5 m, real streets,
    labelled real frames, SemanticKITTI) for several candidates beside the reference, about 30 s
    each: what to score in full."""
    from cad_layer.model import SHIPPED_MODEL
    from cad_train.reports import screen as quick

    with reported_errors():
        reference = against or SHIPPED_MODEL
        paths = list(dict.fromkeys([reference, *models]))
        for path in paths:
            if not path.is_file():
                raise FileNotFoundError(f"no model at {path}")
        v1, vls128 = quick.v1_split(data), quick.vls128_split(data)
        rows = {}
        shown = {path: _relative(path) for path in paths}
        for k, path in enumerate(paths, 1):
            typer.echo(f"[{k}/{len(paths)}] {shown[path]}", err=True)
            rows[shown[path]] = quick.screen_scores(path, v1, vls128=vls128)
        typer.echo(quick.screen_table(rows, shown[reference]))


def _relative(path: Path) -> str:
    """The path as seen from here where it lies below, else as given."""
    try:
        return str(path.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


@app.command()
def scorecard(
    model: Annotated[Path, typer.Argument(help="The candidate: an exported model (.pt).")],
    against: Annotated[Path | None, typer.Option(help="The model it would replace; default the shipped one.")] = None,
    data: Annotated[
        Path, typer.Option(help="Where benchmark v2's and v1's test splits are generated once and kept.")
    ] = Path("data/scorecard"),
    nav_seeds: Annotated[
        int, typer.Option(min=0, help="cad-nav seeds per scenario and mode (0: no navigation gates).")
    ] = 2,
    no_cache: Annotated[
        bool, typer.Option("--no-cache", help="Score both models again even where DATA/scores holds their scores.")
    ] = False,
    json_out: JsonOption = None,
) -> None:
    """Both models gate by gate (benchmarks v2 and v1, real streets, labelled real frames, SemanticKITTI,
    a cad-nav subset, speed) and whether the candidate ships by the rule of docs/training.md."""
    from cad_layer.model import SHIPPED_MODEL
    from cad_train.reports import scorecard as card

    with reported_errors():
        reference = against or SHIPPED_MODEL
        for path in (model, reference):
            if not path.is_file():
                raise FileNotFoundError(f"no model at {path}")
        splits = card.TestSplits.generate(data)
        scores, cached = card.score_pair(
            model, reference, splits, nav_seeds=nav_seeds, cache_folder=None if no_cache else data / "scores"
        )
        for path in cached:
            typer.echo(
                f"{path.name}: quality scores from {data / 'scores'} (same file, code and inputs); speed timed now"
            )
        grid = card.CADModel.load(model).grid
        verdict = card.ship_verdict(
            scores[model], scores[reference], (grid.num_radial, grid.num_directions, grid.radius)
        )
        typer.echo(card.table(scores[model], scores[reference], (model.name, reference.name)))
        typer.echo(f"total change: {verdict['total']:+.1f} noise units")
        typer.echo("ships: yes" if verdict["ship"] else "ships: no: " + "; ".join(verdict["reasons"]))
        if json_out is not None:
            payload = {"candidate": str(model), "reference": str(reference), "verdict": verdict,
                       "scores": {str(k): v for k, v in scores.items()}}  # fmt: skip
            json_out.write_text(json.dumps(payload, indent=1) + "\n")


if __name__ == "__main__":
    app()
