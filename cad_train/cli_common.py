"""What the command-line tools share: the eager --version option and one way to report errors."""

from __future__ import annotations

from typing import Annotated

import typer
from pydantic import ValidationError

from cad_layer import __version__


def version_option(program: str):
    """An eager --version option for a typer callback."""

    def show(value: bool) -> None:
        if value:
            typer.echo(f"{program} {__version__}")
            raise typer.Exit()

    return Annotated[bool, typer.Option("--version", callback=show, is_eager=True, help="Print the version and exit.")]


def fail(error: Exception) -> None:
    """Print the error (one line per pydantic problem) and exit with status 2."""
    if isinstance(error, ValidationError):
        message = "; ".join(f"{'.'.join(map(str, e['loc'])) or 'config'}: {e['msg']}" for e in error.errors())
    else:
        message = str(error)
    typer.secho(f"error: {message}", fg=typer.colors.RED, err=True)
    raise typer.Exit(2)
