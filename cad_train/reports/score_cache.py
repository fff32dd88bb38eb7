"""The scorecard's quality scores kept per model file, so the reference is scored once, not once per
candidate (about 8 of the scorecard's 18 minutes on 2 cores).

An entry is keyed by the model file's sha256 and by a fingerprint of everything else that decides
the scores: the code of cad_train (but NOT_SCORING) and cad_layer, the native module, the configs the test splits are
generated from (TEST_SPLITS: not the training presets, whose run is amended while its reference stays), the real
scans read, and the options. Change any of them and the entry is not found,
so a stale score cannot be read. Speed is never kept: it is timed anew, both models in turns
(scorecard.speed_gates), because this machine's speed moves from day to day.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
from collections.abc import Iterable
from pathlib import Path

import cad_layer
from cad_layer import _native
from cad_train.common.resources import config_file

log = logging.getLogger(__name__)


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


# cad_train's parts that no gate runs (the labeller, the command lines, the long-lived run's loop):
# editing them keeps the kept scores (tests/test_scorecard.py checks the scorecard imports none)
NOT_SCORING = ("label", "cli", "training/long_run")
# the benchmark sets whose test splits the scorecard scores (v2, v1), under config/
TEST_SPLITS = {"v2": "benchmark_v2.yaml", "v1": "benchmark.yaml"}


def _package_files() -> Iterable[Path]:
    training = Path(__file__).resolve().parents[1]  # cad_train, found from here: a report imports no package above it
    for root in (training, Path(cad_layer.__file__).parent):
        skip = [root / part for part in NOT_SCORING] if root == training else []
        yield from sorted(p for p in root.rglob("*.py") if not any(p.is_relative_to(s) for s in skip))
    yield Path(_native.__file__)
    yield from (config_file(name) for name in TEST_SPLITS.values())


def fingerprint(inputs: Iterable[Path], options: dict) -> str:
    """sha256 over the code, the configs, the input files that exist (path and content) and `options`."""
    digest = hashlib.sha256(json.dumps(options, sort_keys=True).encode())
    for path in [*_package_files(), *inputs]:
        if path.is_file():
            digest.update(str(path.name).encode() + _sha256(path).encode())
        elif path.is_dir():
            for child in sorted(p for p in path.rglob("*") if p.is_file()):
                digest.update(str(child.relative_to(path)).encode() + _sha256(child).encode())
        else:
            digest.update(b"absent:" + str(path.name).encode())
    return digest.hexdigest()


class ScoreCache:
    """JSON files under `folder`, one per (model file, fingerprint); written whole or not at all."""

    def __init__(self, folder: Path, fingerprint: str):
        self.folder, self.fingerprint = folder, fingerprint

    def _path(self, model: Path) -> Path:
        return self.folder / f"{_sha256(model)[:20]}-{self.fingerprint[:20]}.json"

    def get(self, model: Path) -> dict[str, float] | None:
        path = self._path(model)
        if not path.is_file():
            return None
        try:
            return {str(k): float(v) for k, v in json.loads(path.read_text()).items()}
        except (ValueError, AttributeError, TypeError) as err:  # a damaged entry is scored again
            log.warning("ignoring the damaged score cache entry %s: %s", path, err)
            return None

    def put(self, model: Path, scores: dict[str, float]) -> None:
        self.folder.mkdir(parents=True, exist_ok=True)
        path = self._path(model)
        tmp = path.with_suffix(".tmp")
        tmp.write_text(json.dumps(scores, indent=1, sort_keys=True) + "\n")
        os.replace(tmp, path)
