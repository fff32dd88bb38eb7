"""cad-label: label CAD borders of your own LiDAR frames in the browser (a local page, offline).

DATA is a KITTI-layout sequence (velodyne/*.bin, poses.txt, a known sensor height), a dataset root
with sequences/ (pick one with --sequence), or a ROS 1 bag with PointCloud2 and tf, converted once
into a sequence beside it. Labels go to DATA/cad/<frame>.data and .category, as cad-train reads them.
"""

from __future__ import annotations

import logging
import webbrowser
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from typing import Annotated

import numpy as np
import typer

from cad_train.common.cli import (
    DataHeightOption,
    EgoBoxOption,
    OdomFrameOption,
    PointsTopicOption,
    command_app,
    parse_ego_box,
    reported_errors,
    version_option,
)

VersionOption = version_option("cad-label")
app = command_app(__doc__, no_args_is_help=False)
DEFAULT_DIRECTIONS, DEFAULT_RADIUS = 384, 15.0  # the paper's grid (cad_layer.grid.GridSpec)


class Prefill(StrEnum):
    model = "model"
    ground_fit = "ground-fit"
    none = "none"


@dataclass(frozen=True)
class SessionOptions:
    """The command line's choices for one labelling session (see `main` for each)."""

    prefill: Prefill = Prefill.model
    model: Path | None = None
    sequence: str | None = None  # which sequence of a dataset root
    directions: int | None = None
    radius: float | None = None
    history: int = 2
    sensor_height: float | None = None
    points_topic: str | None = None  # a bag's PointCloud2 topic
    odom_frame: str = "odom"  # a bag's fixed frame
    vehicle: str | None = None
    ego_box: tuple[float, float, float, float] | None = None


@app.command()
def main(
    data: Annotated[Path, typer.Argument(help="Sequence folder, dataset root, or ROS 1 bag (.bag).")],
    prefill: Annotated[Prefill, typer.Option(help="Border of frames without a label file.")] = Prefill.model,
    model: Annotated[Path | None, typer.Option(help="Model for --prefill model; default the shipped one.")] = None,
    sequence: Annotated[str | None, typer.Option(help="Which sequence of a dataset root.")] = None,
    directions: Annotated[
        int | None, typer.Option(min=8, help="Directions per label; default the labels' or 384.")
    ] = None,
    radius: Annotated[float | None, typer.Option(min=1.0, help="m; default the model's or the labels' (15).")] = None,
    history: Annotated[int, typer.Option(min=0, max=8, help="History frames drawn beside each frame.")] = 2,
    vehicle: Annotated[
        str | None, typer.Option(help="Profile whose band blocks: ugv or car (default: the data's).")
    ] = None,
    sensor_height: DataHeightOption = None,
    ego_box: EgoBoxOption = None,
    points_topic: PointsTopicOption = None,
    odom_frame: OdomFrameOption = "odom",
    host: Annotated[
        str, typer.Option(help="Address to bind (IPv4 or IPv6); beyond loopback others can reach your data.")
    ] = "127.0.0.1",
    allow_origin: Annotated[
        list[str], typer.Option(help="Another origin that may read and write, as http://host:8000; repeatable.")
    ] = [],  # noqa: B006 (typer reads the default)
    port: Annotated[int, typer.Option(min=0, max=65535, help="0 picks a free port.")] = 8765,
    browser: Annotated[bool, typer.Option(help="Open the page in the default browser.")] = True,
    version: VersionOption = False,
) -> None:
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    with reported_errors():
        box = parse_ego_box(ego_box)
        options = SessionOptions(
            prefill=prefill,
            model=model,
            sequence=sequence,
            directions=directions,
            radius=radius,
            history=history,
            sensor_height=sensor_height,
            points_topic=points_topic,
            odom_frame=odom_frame,
            vehicle=vehicle,
            ego_box=box,
        )
        session = open_session(data, options)
        from cad_train.label.server import LabelServer

        server = LabelServer(session, host, port, tuple(allow_origin))
    summary = session.summary()
    typer.echo(
        f"cad-label: {session.sequence.path} - {len(session)} frames, {summary['labelled']} labelled, "
        f"{session.num_directions} directions to {session.radius:g} m, pre-fill: {session.prefill_name}"
    )
    if server.exposed:
        typer.echo(
            f"WARNING: bound to {host}: every machine that reaches port {server.server_address[1]} can read these "
            "frames and write their labels. Requests must still name this machine as Host, and writes come from "
            "its own page or an --allow-origin (docs/labelling.md, Security).",
            err=True,
        )
    typer.echo(f"open {server.url}  (Ctrl+C stops; every edit is already saved)")
    if browser:
        webbrowser.open(server.url)
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        typer.echo("stopped")
    finally:
        server.server_close()


def open_session(data: Path, options: SessionOptions = SessionOptions()):
    """The LabelSession for the command line's arguments (raises with a message that says what to fix)."""
    from cad_layer import GridSpec
    from cad_layer.ground import crop_ego_body
    from cad_train.common.profiles import vehicle_profile
    from cad_train.data.kitti import find_sequences
    from cad_train.label.frames import LabelSession

    if not data.exists():
        raise FileNotFoundError(f"{data}: no such file or folder")
    if data.is_file():
        if data.suffix != ".bag":
            raise ValueError(f"{data}: give a sequence folder, a dataset root or a ROS 1 bag (.bag)")
        data = _converted_bag(data, options.points_topic, options.odom_frame)
    found = find_sequences(data, options.sensor_height)
    if options.sequence is not None:
        found = [s for s in found if s.name == options.sequence]
        if not found:
            raise ValueError(f"{data}: no sequence {options.sequence!r}")
    if len(found) > 1:
        names = ", ".join(s.name for s in found[:8])
        raise ValueError(f"{data}: {len(found)} sequences ({names}...); pick one with --sequence")
    seq = found[0]
    method, name, grid = None, "free", None
    prefill = options.prefill
    if prefill is Prefill.model:
        from cad_layer.model import SHIPPED_MODEL
        from cad_train.methods.registry import CADMethod

        path = options.model or SHIPPED_MODEL
        cad = CADMethod(Path(path))
        method, name, grid = cad.predict, f"model {Path(path).name}", (cad.num_directions, cad.radius)
    directions = options.directions or _label_directions(seq) or DEFAULT_DIRECTIONS  # a model's grid may be coarser
    radius = options.radius or (grid[1] if grid else seq.meta.get("grid", {}).get("radius", DEFAULT_RADIUS))
    if prefill is Prefill.ground_fit:
        from cad_train.methods.registry import make_method

        fit = make_method("ground-fit", GridSpec(radius=radius, num_directions=directions))
        method, name = fit.predict, "ground-fit"
    profile = None if options.vehicle is None else vehicle_profile(options.vehicle)
    if options.ego_box is not None:
        crop_ego_body(np.zeros((0, 4)), options.ego_box)  # refuses a bad box now, not at the first frame
    grid = GridSpec(radius=radius, num_directions=directions)
    return LabelSession(seq, grid, method, name, options.history, profile, options.ego_box)


def _label_directions(seq) -> int | None:
    """The direction count of the sequence's existing labels (the first file's), if any."""
    files = sorted((seq.path / "cad").glob("*.data"))
    return files[0].stat().st_size // 8 if files else None


def _converted_bag(bag: Path, points_topic: str | None, odom_frame: str) -> Path:
    from cad_train.data.bags import bag_to_sequence

    out = bag.with_name(f"{bag.stem}.cad-label")
    if (out / "velodyne").is_dir() and (out / "poses.txt").exists():
        typer.echo(f"cad-label: using {out}, converted from {bag.name} before")
        return out
    typer.echo(f"cad-label: converting {bag.name} into {out} (once)")
    return bag_to_sequence(bag, out, points_topic=points_topic, odom_frame=odom_frame)
