"""What the command-line tools share: the eager --version option and one way to report errors."""

from __future__ import annotations

import contextlib
from typing import Annotated

import typer
from pydantic import ValidationError

from cad_layer import __version__


def command_app(help: str | None, *, no_args_is_help: bool = True) -> typer.Typer:
    """A typer app as every cad-* command makes it. Click's plain help layout, not rich's panels:
    at 80 columns rich cuts long option names (`--labeled-fracti…`), click wraps the help instead."""
    return typer.Typer(help=help, no_args_is_help=no_args_is_help, add_completion=False, rich_markup_mode=None)


def version_option(program: str):
    """An eager --version option for a typer callback."""

    def show(value: bool) -> None:
        if value:
            typer.echo(f"{program} {__version__}")
            raise typer.Exit()

    return Annotated[bool, typer.Option("--version", callback=show, is_eager=True, help="Print the version and exit.")]


# Options several commands take with the same meaning (cad-label, cad-train autolabel).
DataHeightOption = Annotated[float | None, typer.Option(help="m of the LiDAR above the ground, if not in the data.")]
EgoBoxOption = Annotated[
    str | None,
    typer.Option(
        help="Crop the vehicle's own returns: front, back, left, right in m around the LiDAR, as 3,3,1.2,2.1."
    ),
]
PointsTopicOption = Annotated[str | None, typer.Option(help="A bag's PointCloud2 topic (when it has several).")]
OdomFrameOption = Annotated[str, typer.Option(help="A bag's fixed frame for the poses.")]


def parse_ego_box(text: str | None) -> tuple[float, ...] | None:
    """--ego-box front,back,left,right (m around the LiDAR); cad_layer.ground.crop_ego_body checks
    the values where it crops."""
    if not text:
        return None
    try:
        return tuple(float(v) for v in text.split(","))
    except ValueError:
        raise ValueError(f"--ego-box: give front,back,left,right in metres, got {text!r}") from None


@contextlib.contextmanager
def reported_errors(*extra: type[BaseException]):
    """Around a command's work: what the user's input or machine can get wrong (a bad config or
    value, a missing file, a full disk, and `extra`) ends it with one line and status 2, not a
    traceback. Each CLI command runs inside one."""
    try:
        yield
    except (ValidationError, ValueError, OSError, *extra) as error:
        fail(error)


def fail(error: Exception) -> None:
    """Print the error (one line per pydantic problem) and exit with status 2."""
    if isinstance(error, ValidationError):
        message = "; ".join(f"{'.'.join(map(str, e['loc'])) or 'config'}: {e['msg']}" for e in error.errors())
    else:
        message = str(error)
    typer.secho(f"error: {message}", fg=typer.colors.RED, err=True)
    raise typer.Exit(2)
