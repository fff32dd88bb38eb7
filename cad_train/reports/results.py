"""`cad-eval report`: docs/results.md from the cad-sim benchmark set, every number produced here.

1. each baseline's parameters are chosen on the training split (`cad-eval tune`);
2. the shipped model and the baselines are scored on the whole test split;
3. the ablation and semi-supervised study models are trained (or reused) and scored;
4. the tables, plots and the notes on where we differ from the paper are written.
"""

from __future__ import annotations

import hashlib
import json
import logging
import platform
from dataclasses import dataclass
from pathlib import Path

import torch

from cad_layer import GridSpec
from cad_layer.model import SHIPPED_MODEL, CADModel
from cad_train.common.doc_sections import keep_sections
from cad_train.evaluation.runner import evaluate
from cad_train.evaluation.session import dataset_selection, write_plots
from cad_train.evaluation.tune import tune
from cad_train.methods.registry import make_method
from cad_train.reports import studies
from cad_train.reports.results_text import render
from cad_train.training.config import CADConfig

log = logging.getLogger(__name__)
SHIPPED = SHIPPED_MODEL
BASELINES = ("height-band", "height-band-merged", "ground-fit")
TUNE_STRIDE, STUDY_STRIDE = 10, 2


@dataclass(frozen=True)
class StudyBudget:
    config: Path
    epochs: int
    max_samples: int
    labeled_fraction: float


class ScoreCache:
    """Scores of (method file or parameters, frame selection), kept in work/scores."""

    def __init__(self, folder: Path, grid: GridSpec):
        self.folder, self.grid = folder, grid
        folder.mkdir(parents=True, exist_ok=True)

    def score(self, spec: str, params: dict, selection, name: str, tag: str, keep_records: bool = False):
        key = hashlib.sha256(
            json.dumps([_identity(spec, params), [(s.name, f) for s, f in selection]]).encode()
        ).hexdigest()[:16]
        path = self.folder / f"{name}-{tag}-{key}.json"
        if path.exists() and not keep_records:
            return json.loads(path.read_text())
        method = make_method(spec, self.grid, params)
        result = evaluate(method, selection, keep_records=keep_records)
        row = result.as_dict() | {"method": name}
        path.write_text(json.dumps(row, indent=1))
        return (row, result) if keep_records else row


def _identity(spec: str, params: dict) -> str:
    if spec in params:
        return json.dumps(params[spec], sort_keys=True)
    return hashlib.sha256(Path(spec).read_bytes()).hexdigest()


def write_report(data: Path, out: Path, work: Path, model: Path | None, budget: StudyBudget, device: str) -> Path:
    model = model or SHIPPED
    figures = out.parent / "figures"
    shipped = CADModel.load(model)
    grid = GridSpec(radius=shipped.grid.radius, num_directions=shipped.grid.num_directions)
    cache = ScoreCache(work / "scores", grid)

    params, tried = tune(dataset_selection(data, "train", None, TUNE_STRIDE), grid)
    (work / "baseline_params.json").write_text(json.dumps(params, indent=1) + "\n")
    test = dataset_selection(data, "test", None, 1)
    main, results = [], []
    for spec, name in [(str(model), model.stem), *((b, b) for b in BASELINES)]:
        row, result = cache.score(spec, params, test, name, "test", keep_records=True)
        main.append(row)
        results.append(result)
    plots = write_plots(results, test, figures / "results")

    base = CADConfig.load(budget.config)
    study_test = dataset_selection(data, "test", None, STUDY_STRIDE)
    ablation = {}
    for row, run in studies.ablation_runs(base, budget.epochs, budget.max_samples).items():
        path = studies.trained_model(run, data, work, device)
        ablation[row] = cache.score(str(path), params, study_test, run.slug, "test")
    semi = {}
    for (group, row), run in studies.semi_runs(base, budget.epochs, budget.labeled_fraction).items():
        path = studies.trained_model(run, data, work, device)
        for role, g in (("primary", group), ("comparison", studies.OTHER_GROUP[group])):
            selection = dataset_selection(data, "test", g, STUDY_STRIDE)
            semi[(group, row, role)] = cache.score(str(path), params, selection, run.slug, f"test{g}")
    context = {
        "data": data,
        "model": model,
        "model_meta": shipped.meta,
        "budget": budget,
        "device": device
        if device != "cpu"
        else f"CPU ({platform.processor() or platform.machine()}, {torch.get_num_threads()} threads)",
        "params": params,
        "tried": tried,
        "main": main,
        "test_frames": sum(len(f) for _, f in test),
        "study_frames": sum(len(f) for _, f in study_test),
        "ablation": ablation,
        "semi": semi,
        "plots": [p.relative_to(out.parent) for p in plots],
    }
    out.write_text(keep_sections(render(context), out))  # the marked sections have their own commands
    return out
