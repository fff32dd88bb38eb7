"""Every command's --help reads whole in an 80-column terminal: no line runs past it, no option name
is cut, every option is listed."""

import pytest
import typer
from typer.testing import CliRunner

from cad_train.cli import eval as cad_eval
from cad_train.cli import label, nav, sim, train

APPS = {"cad-sim": sim.app, "cad-train": train.app, "cad-eval": cad_eval.app, "cad-nav": nav.app,
        "cad-label": label.app}  # fmt: skip


def commands(name: str, command, path: tuple[str, ...] = ()):
    yield name, path, command
    if hasattr(command, "commands"):  # a group (typer carries its own copy of click's classes)
        for sub, child in command.commands.items():
            yield from commands(name, child, (*path, sub))


CASES = [case for name, app in APPS.items() for case in commands(name, typer.main.get_command(app))]


def test_every_command_is_listed():
    listed = {(name, " ".join(path)) for name, path, _ in CASES}
    assert ("cad-train", "fit") in listed and ("cad-train", "label semantickitti") in listed
    assert ("cad-eval", "scorecard") in listed and ("cad-label", "") in listed and len(listed) >= 25


@pytest.mark.parametrize(("name", "path", "command"), CASES, ids=[" ".join((n, *p)) for n, p, _ in CASES])
def test_help_fits_80_columns(name, path, command):
    result = CliRunner().invoke(APPS[name], [*path, "--help"], env={"COLUMNS": "80"}, prog_name=name)
    assert result.exit_code == 0, result.output
    text = result.output
    too_long = [line for line in text.splitlines() if len(line) > 80]
    assert not too_long, f"{len(too_long)} lines over 80 columns, first: {too_long[0]!r}"
    assert "…" not in text
    for param in command.params:
        for opt in (*param.opts, *param.secondary_opts):
            if opt.startswith("--"):
                assert opt in text, f"{opt} missing from: {text}"
