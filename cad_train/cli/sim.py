"""cad-sim: generate synthetic LiDAR sequences with exact CAD ground truth, and look at them."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer
import yaml

from cad_train.common.cli import command_app, fail, reported_errors, version_option
from cad_train.common.resources import config_file

VersionOption = version_option("cad-sim")
app = command_app(__doc__)
BENCHMARK_SET = config_file("benchmark.yaml")  # the installed copy, or the repository's config/


@app.callback()
def main(
    version: VersionOption = False,
) -> None:
    """Synthetic worlds, a LiDAR ray caster and exact CAD ground truth."""


def _parse_params(pairs: list[str]) -> dict:
    params = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise typer.BadParameter(f"--param takes key=value, got {pair!r}")
        params[key] = yaml.safe_load(value)
    return params


@app.command()
def generate(
    out: Annotated[Path, typer.Option(help="Dataset root; writes sequences/<sequence>/ in it.")],
    scenario: Annotated[str, typer.Option(help="Scenario family (see `cad-sim list`).")] = "street",
    frames: Annotated[int, typer.Option(help="Number of frames.")] = 50,
    seed: Annotated[int, typer.Option(help="Seed of the world and of the sensor noise.")] = 0,
    sensor: Annotated[str, typer.Option(help="A sensor model: `cad-sim list` shows all 19.")] = "vlp16",
    vehicle: Annotated[str | None, typer.Option(help="Vehicle profile (ugv, car); default by sensor.")] = None,
    mount_height: Annotated[float | None, typer.Option(help="LiDAR height above ground (m).")] = None,
    sequence: Annotated[str, typer.Option(help="Sequence name.")] = "00",
    param: Annotated[list[str], typer.Option(help="Scenario parameter key=value, repeatable.")] = [],  # noqa: B006
    bag: Annotated[Path | None, typer.Option(help="Also write a ROS 1 bag here.")] = None,
) -> None:
    """Generate one sequence in the KITTI-style layout (and optionally a ROS 1 bag)."""
    from cad_train.sim.generate import SequenceConfig, generate_sequence

    with reported_errors():
        config = SequenceConfig(
            scenario=scenario,
            frames=frames,
            seed=seed,
            sensor=sensor,
            vehicle=vehicle,
            sensor_height=mount_height,
            sequence=sequence,
            params=_parse_params(param),
        )
        path = generate_sequence(config, out, bag)
    typer.echo(f"wrote {config.frames} frames to {path}" + (f" and {bag}" if bag else ""))


@app.command()
def preview(
    dataset: Annotated[Path, typer.Argument(help="Dataset root (with sequences/) or one sequence folder.")],
    out: Annotated[Path, typer.Option(help="PNG to write.")] = Path("preview.png"),
    sequence: Annotated[str, typer.Option(help="Sequence name.")] = "00",
    frame: Annotated[list[int], typer.Option(help="Frame index, repeatable.")] = [0],  # noqa: B006
) -> None:
    """Top view of frames: points, the ground-truth CAD border and its categories."""
    from cad_layer import GridSpec
    from cad_train.sim.preview import preview as draw

    folder = dataset if (dataset / "cad" / "meta.json").exists() else dataset / "sequences" / sequence
    meta_file = folder / "cad" / "meta.json"
    if not meta_file.exists():
        fail(FileNotFoundError(f"no {meta_file}: not a cad-sim sequence"))
    meta = json.loads(meta_file.read_text())
    with reported_errors():
        draw(
            folder,
            list(frame),
            out,
            GridSpec(radius=meta["grid"]["radius"], num_directions=meta["grid"]["num_directions"]),
            f"{meta['config']['scenario']} / {meta['sensor']['name']}",
        )
    typer.echo(f"wrote {out}")


@app.command()
def benchmark(
    out: Annotated[Path, typer.Option(help="Dataset root for the whole set.")],
    config: Annotated[Path, typer.Option(help="Benchmark set description (YAML).")] = BENCHMARK_SET,
    bags: Annotated[bool, typer.Option(help="Also write a ROS 1 bag per sequence.")] = False,
    split: Annotated[str | None, typer.Option(help="Only this split: train, val or test.")] = None,
    only: Annotated[list[str] | None, typer.Option(help="Only this sequence; repeatable.")] = None,
    max_frames: Annotated[int | None, typer.Option(min=1, help="Cut every sequence to this many frames.")] = None,
) -> None:
    """Generate the standard benchmark set described in one config file (or a part of it)."""
    from cad_train.sim.benchmark_set import generate_benchmark_set, load_benchmark_set

    with reported_errors():
        spec = load_benchmark_set(config).subset(split, only, max_frames)
        paths = generate_benchmark_set(spec, out, bags)
    typer.echo(f"wrote {len(paths)} sequence{'s' * (len(paths) != 1)} to {out}")


@app.command()
def realism(
    real: Annotated[Path, typer.Option(help="A real .bin scan (float32 x y z intensity, sensor frame).")],
    out: Annotated[Path, typer.Option(help="PNG with both frames and their distributions.")] = Path("realism.png"),
    sensor: Annotated[str, typer.Option(help="The cad-sim sensor model of the real scan's LiDAR.")] = "hdl64",
    sensor_height: Annotated[float, typer.Option(help="m of the LiDAR above the ground.")] = 1.73,
) -> None:
    """Compare a real scan with a synthetic street frame of the same sensor and height; prints a table."""
    from cad_train.sim.realism import compare, markdown_table
    from cad_train.sim.sensors import sensor_model

    if not real.exists():
        fail(FileNotFoundError(f"no scan at {real}"))
    with reported_errors():
        sensor_model(sensor)
        real_stats, synthetic_stats = compare(real, real.with_suffix(".label"), out, sensor, sensor_height)
    typer.echo(markdown_table(real_stats, synthetic_stats))
    typer.echo(f"wrote {out}")


@app.command()
def live(
    scenario: Annotated[str, typer.Option(help="A cad-nav scenario: driveway, sidewalk, corridor, stairhall.")] = (
        "driveway"
    ),
    mode: Annotated[str, typer.Option(help="static or dynamic.")] = "static",
    seed: Annotated[int, typer.Option(min=0)] = 0,
) -> None:
    """A ROS 1 node: the scenario's robot publishes its LiDAR, tf and /clock and obeys cmd_vel
    (needs a roscore and use_sim_time; launch/nav_sandbox.launch starts everything)."""
    with reported_errors(ImportError):
        from cad_train.nav.ros_world import main as serve
        from cad_train.nav.scenarios import build_scenario

        build_scenario(scenario, mode, seed)  # an unknown scenario fails here, before ROS
    summary = serve(scenario, mode, seed)
    typer.echo(json.dumps(summary))


@app.command(name="list")
def list_scenarios() -> None:
    """Scenario families with their parameters, sensors and vehicle profiles."""
    from cad_train.common.profiles import PROFILES
    from cad_train.sim.scenarios import FAMILIES
    from cad_train.sim.sensors import SENSORS

    for name, (model, _) in FAMILIES.items():
        fields = ", ".join(f"{k}={v.default}" for k, v in model.model_fields.items())
        typer.echo(f"{name}: {fields}")
    typer.echo("sensors: " + ", ".join(f"{s.name} ({s.num_beams} beams)" for s in SENSORS.values()))
    typer.echo(
        "vehicles: "
        + ", ".join(
            f"{p.name} (height {p.vehicle_height} m, step {p.step_height} m, sensor {p.sensor_height} m)"
            for p in PROFILES.values()
        )
    )


if __name__ == "__main__":
    app()
