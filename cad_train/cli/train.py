"""cad-train: train CADNet, export it for the runtime, and make CAD labels for real data."""

from __future__ import annotations

import logging
from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer

from cad_train.common.cli import (
    DataHeightOption,
    EgoBoxOption,
    OdomFrameOption,
    PointsTopicOption,
    command_app,
    reported_errors,
    version_option,
)
from cad_train.common.resources import config_file
from cad_train.label.recording import PoseSource

VersionOption = version_option("cad-train")


class CandidateWeights(StrEnum):
    average = "average"
    raw = "raw"
    soup = "soup"


app = command_app(__doc__)
DEFAULT_PRESET = config_file("cpu.yaml")  # the installed copy, or the repository's config/
label_app = command_app("Make CAD labels (cad/<frame>.data) for a dataset.")
app.add_typer(label_app, name="label")


@app.callback()
def main(
    version: VersionOption = False,
) -> None:
    """CADNet training, export and labels."""
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")


def _unlabeled_folders(sources: list[Path], cache: Path) -> list[Path]:
    """Folders as they are; bags converted once into KITTI-style sequences under `cache`."""
    from cad_train.data.bags import bag_to_sequence

    folders = []
    for source in sources:
        if source.suffix == ".bag":
            target = cache / source.stem
            folders.append(target if (target / "poses.txt").exists() else bag_to_sequence(source, target))
        else:
            folders.append(source)
    return folders


@app.command()
def fit(
    data: Annotated[list[Path], typer.Option(help="Labelled dataset root or sequence folder; repeatable.")],
    out: Annotated[Path, typer.Option(help="Run folder: checkpoints, metrics.csv, config.yaml.")],
    config: Annotated[Path, typer.Option(help="Preset or config file (one schema, config/*.yaml).")] = DEFAULT_PRESET,
    unlabeled: Annotated[list[Path], typer.Option(help="Unlabelled dataset folder or ROS 1 bag; repeatable.")] = [],  # noqa: B006
    device: Annotated[str, typer.Option(help="cpu or cuda.")] = "cpu",
    resume: Annotated[bool, typer.Option(help="Continue from out/checkpoints/last.pt.")] = False,
    init: Annotated[
        Path | None, typer.Option(help="Start from the weights of this checkpoint or exported model (fine-tune).")
    ] = None,
    labeled_fraction: Annotated[float | None, typer.Option(help="Keep labels of this share of frames.")] = None,
    labeled_frames: Annotated[Path | None, typer.Option(help="File of sequence/frame keys that keep labels.")] = None,
    epochs: Annotated[int | None, typer.Option(help="Override the config's epochs.")] = None,
    max_samples: Annotated[int | None, typer.Option(help="Cap training samples (quick runs).")] = None,
    workers: Annotated[int | None, typer.Option(help="DataLoader worker processes.")] = None,
    labeled_only: Annotated[bool, typer.Option(help="Leave out the data's unlabelled sequences.")] = False,
    rest_unlabeled: Annotated[
        bool, typer.Option(help="With --labeled-fraction/--labeled-frames: the other frames train unlabelled.")
    ] = False,
) -> None:
    """Train CADNet (supervised, or semi-supervised with --unlabeled). Under torchrun: DDP."""
    from cad_train.data.selection import select
    from cad_train.training.config import CADConfig
    from cad_train.training.fit import fit as run_fit

    with reported_errors():
        cfg = CADConfig.load(config)
        overrides = {
            k: v
            for k, v in {
                "epochs": epochs,
                "max_samples_per_epoch": max_samples,
                "workers": workers,
                "labeled_fraction": labeled_fraction,
            }.items()
            if v is not None
        }
        cfg = cfg.model_copy(update={"train": cfg.train.model_copy(update=overrides)})
        cfg = CADConfig(**cfg.model_dump())  # validate the overrides
        keys = set(labeled_frames.read_text().split()) if labeled_frames else None
        folders = _unlabeled_folders(unlabeled, out / "cache")
        train_refs, val_refs = select(
            data,
            folders,
            cfg.train.labeled_fraction,
            keys,
            cfg.train.frame_stride,
            cfg.train.seed,
            not labeled_only,
            rest_unlabeled,
        )
        summary = {"data": [str(p) for p in data], "unlabeled": [str(p) for p in unlabeled]}
        best = run_fit(cfg, train_refs, val_refs, out, device, resume, summary, init)
    typer.echo(f"best checkpoint: {best}")


@app.command()
def run(
    name: Annotated[str, typer.Argument(help="The run: its state lives in models/training/NAME/.")] = "cpu_rt_half",
    config: Annotated[
        Path | None, typer.Option(help="Run settings (config/runs/*.yaml); needed to start, checked on a resume.")
    ] = None,
    hours: Annotated[float, typer.Option(min=0.0, help="Train this long, then checkpoint and stop.")] = 1.0,
    device: Annotated[str, typer.Option(help="cpu or cuda.")] = "cpu",
    threads: Annotated[int | None, typer.Option(min=1, help="torch threads of the trainer.")] = None,
    world_workers: Annotated[int, typer.Option(min=1, help="Processes drawing and simulating worlds.")] = 1,
    nice: Annotated[int, typer.Option(min=0, max=19, help="Niceness of the world workers.")] = 0,
    candidate: Annotated[
        Path | None, typer.Option(help="Only write the run's candidate (its averaged weights) as a checkpoint here.")
    ] = None,
    root: Annotated[Path, typer.Option(help="Folder of the runs (scratch runs elsewhere).")] = Path("models/training"),
    max_samples: Annotated[
        int | None, typer.Option(min=1, help="Stop once the run has seen this many samples in all.")
    ] = None,
    curve_into: Annotated[
        Path | None, typer.Option(help="Only write the run's curve (metrics.csv) into this document's marked section.")
    ] = None,
    amend: Annotated[
        bool, typer.Option(help="On a resume, take --config's settings beyond the grid, model and worlds.")
    ] = False,
    weights: Annotated[
        CandidateWeights,
        typer.Option(help="With --candidate: the running average, the weights as they are, or the soup (soup_from)."),
    ] = CandidateWeights.average,
    cooldown: Annotated[
        int | None,
        typer.Option(
            min=8,
            help="With --candidate: first train a branch of this many samples from a full sample pool, the "
            "rate decaying to zero, and write its --weights (the run's state stays as it is).",
        ),
    ] = None,
) -> None:
    """Start or resume the long-lived training run on freshly drawn worlds (docs/training.md)."""
    from cad_train.training.long_run.run import LongRun, SessionLimits, curve_section, curve_table, open_run, train

    with reported_errors():
        if curve_into is not None:
            from cad_train.common.doc_sections import replace_section

            text = replace_section(
                curve_into.read_text(), curve_section(root / name), curve_table(root / name), at_end=True
            )
            curve_into.write_text(text)
            typer.echo(f"wrote the curve of {root / name} into {curve_into}")
            return
        if cooldown is not None:
            if candidate is None:
                raise ValueError("--cooldown needs --candidate: where to write the cooled-down weights")
            from cad_train.training.long_run.cooldown import cooldown as cool

            limits = SessionLimits(hours, device, threads, world_workers, nice)
            scores = cool(name, cooldown, candidate, limits, root, weights.value)
            typer.echo(f"wrote {candidate} after a cooldown of {cooldown} samples: {scores} (then cad-train export it)")
            return
        if candidate is not None:
            folder, settings, resuming = open_run(name, config, root)
            if not resuming:
                raise FileNotFoundError(f"{folder} has no state.pt yet: train it first")
            held = LongRun(folder, settings, torch_device("cpu"))
            held.load()
            typer.echo(f"wrote {held.candidate(candidate, weights.value)} (then cad-train export it)")
            return
        limits = SessionLimits(hours, device, threads, world_workers, nice, max_samples)
        row = train(name, config, limits, root, amend)
        typer.echo(f"{root / name}: {row}")


@app.command()
def autolabel(
    recording: Annotated[
        Path,
        typer.Argument(
            help="A ROS 1 bag (PointCloud2, with tf or without) or a KITTI-layout sequence folder "
            "(with poses.txt or without)."
        ),
    ],
    out: Annotated[Path, typer.Option(help="Sequence folder to write: velodyne/, poses.txt, sensor.yaml, cad/.")],
    vehicle: Annotated[str, typer.Option(help="Vehicle profile whose step and height decide what blocks.")] = "ugv",
    sensor_height: DataHeightOption = None,
    ego_box: EgoBoxOption = None,
    points_topic: PointsTopicOption = None,
    odom_frame: OdomFrameOption = "odom",
    poses: Annotated[
        PoseSource,
        typer.Option(
            help="Where the frames' poses come from: the recording (tf, poses.txt), unchecked; KISS-ICP "
            "odometry on the scans; or auto: the recording's unless KISS-ICP's hold the scans clearly better "
            "together (drifting tf), KISS-ICP where the recording has none."
        ),
    ] = PoseSource.auto,
    window: Annotated[int, typer.Option(min=1, help="Frames labelled from one map.")] = 100,
    margin: Annotated[int, typer.Option(min=0, help="Frames before and after a window in its map.")] = 60,
    overwrite: Annotated[bool, typer.Option(help="Replace --out if it exists.")] = False,
) -> None:
    """Label a recording offline from its own past and future (a static map per window of frames):
    cad/<frame>.data and .category by cad-sim's rules, and a .confidence per direction."""
    import tempfile

    from cad_train.common.cli import parse_ego_box
    from cad_train.common.profiles import vehicle_profile
    from cad_train.label.autolabel import AutolabelSettings
    from cad_train.label.autolabel import autolabel as run_autolabel
    from cad_train.label.recording import open_recording

    with reported_errors(), tempfile.TemporaryDirectory(prefix="cad-autolabel-") as tmp:
        box = parse_ego_box(ego_box)
        if out.exists() and not overwrite:
            raise FileExistsError(f"{out} exists: choose another --out or pass --overwrite")
        opened = open_recording(recording, Path(tmp), poses, sensor_height, points_topic, odom_frame)
        sequence, used = opened.sequence, opened.source
        settings = AutolabelSettings(window=window, margin=margin, ego_box=box)
        written = run_autolabel(sequence, out, vehicle_profile(vehicle), settings, overwrite, opened.poses, used)
    typer.echo(f"autolabel: poses from {used}; wrote {len(sequence)} labelled frames to {written}")


def torch_device(name: str):
    from cad_train.training.devices import resolve_device

    return resolve_device(name)


@app.command()
def export(
    checkpoint: Annotated[Path, typer.Argument(help="A checkpoint written by `cad-train fit`.")],
    out: Annotated[Path, typer.Option(help="TorchScript model file to write.")] = Path("model.pt"),
    decode_quantile: Annotated[
        float | None,
        typer.Option(
            help="Decode each ray to the first distance whose cumulative probability reaches this "
            "(0 < q < 1; 1/3: passing the border costs twice falling short of it); default the most probable "
            "distance (argmax). docs/training.md says how the shipped model's was chosen.",
        ),
    ] = None,
) -> None:
    """Export a checkpoint as a TorchScript model carrying its metadata."""
    from cad_train.training.export import export as run_export

    with reported_errors():
        path = run_export(checkpoint, out, decode_quantile)
    rule = "argmax" if decode_quantile is None else f"the {decode_quantile:g} quantile"
    typer.echo(f"wrote {path} (rays decode to {rule})")


@app.command()
def blend(
    checkpoint: Annotated[Path, typer.Argument(help="A checkpoint of `cad-train fit --init MODEL`.")],
    init: Annotated[Path, typer.Option(help="The model or checkpoint the fine-tune started from.")],
    keep: Annotated[float, typer.Option(min=0.0, max=1.0, help="Share of the fine-tuned weights.")] = 0.7,
    out: Annotated[Path, typer.Option(help="Checkpoint to write (then `cad-train export` it).")] = Path("blended.pt"),
) -> None:
    """Blend a fine-tune's weights with its init's (WiSE-FT): keep * fine-tuned + (1 - keep) * init."""
    from cad_train.training.blend import blend_checkpoint

    with reported_errors():
        path = blend_checkpoint(checkpoint, init, keep, out)
    typer.echo(f"wrote {path} ({keep:g} of {checkpoint.name}, {1 - keep:g} of {init.name})")


@app.command()
def soup(
    checkpoints: Annotated[list[Path], typer.Argument(help="Two checkpoints or more of one configuration.")],
    share: Annotated[
        list[float] | None, typer.Option(help="Each checkpoint's share, in order (default: equal); normalised.")
    ] = None,
    out: Annotated[Path, typer.Option(help="Checkpoint to write (then `cad-train export` it).")] = Path("soup.pt"),
) -> None:
    """Average several checkpoints' weights (a model soup): states of a long run kept apart."""
    from cad_train.training.blend import soup_checkpoints

    with reported_errors():
        path = soup_checkpoints(checkpoints, out, share or None)
    typer.echo(f"wrote {path} (the mean of {len(checkpoints)} checkpoints)")


@app.command()
def evaluate(
    checkpoint: Annotated[Path, typer.Argument(help="A checkpoint written by `cad-train fit`.")],
    data: Annotated[Path, typer.Option(help="Dataset root with a benchmark.yaml (cad-sim benchmark).")],
    split: Annotated[str, typer.Option(help="Which split of benchmark.yaml to score.")] = "test",
    group: Annotated[str | None, typer.Option(help="Only sequences of this group.")] = None,
) -> None:
    """Accuracy, MAE and confidence per category of a checkpoint on one split (labelled frames)."""
    import torch

    from cad_train.data.metrics import markdown_table
    from cad_train.data.samples import CADDataset
    from cad_train.data.selection import benchmark_refs
    from cad_train.training.export import load_checkpoint
    from cad_train.training.loaders import make_loader
    from cad_train.training.loop import evaluate as run_evaluate

    with reported_errors():
        net, cfg, _ = load_checkpoint(checkpoint)
        match = {"split": split} | ({"group": group} if group else {})
        refs = [r for r in benchmark_refs(data, cfg.train.frame_stride, **match) if r.sequence.has_label(r.index)]
        loader = make_loader(CADDataset(refs, cfg.grid, cfg.model.num_history), cfg, shuffle=False)
        scores = run_evaluate(net, loader, cfg.grid, torch.device("cpu"))
    typer.echo(f"{len(refs)} frames of split {split}" + (f", group {group}" if group else ""))
    typer.echo(markdown_table(scores))


@label_app.command("semantickitti")
def label_semantickitti(
    dataset: Annotated[Path, typer.Argument(help="SemanticKITTI root (sequences/) or one sequence folder.")],
    vehicle: Annotated[str, typer.Option(help="Vehicle profile whose semantics the labels follow.")] = "car",
    window: Annotated[int, typer.Option(help="Static points of this many frames either side are added.")] = 5,
    num_directions: Annotated[int, typer.Option(help="Directions per label file.")] = 384,
    radius: Annotated[float, typer.Option(help="R (m).")] = 15.0,
) -> None:
    """CAD labels from SemanticKITTI semantic labels and poses (class mapping: docs/training.md)."""
    from cad_layer import GridSpec
    from cad_train.common.profiles import vehicle_profile
    from cad_train.data.kitti import SENSOR_FILE, find_sequences
    from cad_train.data.semantickitti import label_sequence

    with reported_errors():
        grid = GridSpec(radius=radius, num_directions=num_directions)
        profile = vehicle_profile(vehicle)
        for seq in find_sequences(dataset):
            typer.echo(f"{seq.path}: {label_sequence(seq.path, grid, profile, window)} frames labelled")
            mount = seq.path / SENSOR_FILE
            if not mount.exists():  # the models need the LiDAR's height; KITTI's is the car profile's
                mount.write_text(f"sensor_height: {profile.sensor_height}  # the {profile.name} profile's mount\n")
                typer.echo(f"{mount}: wrote sensor_height {profile.sensor_height} m")


if __name__ == "__main__":
    app()
