"""The project's own files a command falls back on (presets, benchmark sets): the repository's
config/ in a checkout (an editable install, whose installed copy would go stale), else the copy a
wheel installs as cad_train/config. A path given on the command line is always used as it is."""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

REPOSITORY_CONFIG = Path(__file__).resolve().parents[2] / "config"


def config_file(relative: str) -> Path:
    """config/<relative>, from the checkout or the installed package."""
    checkout = REPOSITORY_CONFIG / relative
    return checkout if checkout.exists() else Path(str(files("cad_train") / "config" / relative))
