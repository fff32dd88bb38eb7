"""The models behind docs/results.md's ablation and semi-supervised tables, trained on demand.

Each study run is a CADConfig derived from one preset (config/cpu.yaml by default) with one change,
trained on the cad-sim benchmark set and exported to `<work>/models/<slug>.pt`. A model already
exported with the same configuration and data is reused, so an interrupted report resumes.
"""

from __future__ import annotations

import json
import logging
import shutil
from dataclasses import dataclass, field
from pathlib import Path

from cad_layer.model import CADModel
from cad_train.data.selection import benchmark_refs, keep_labels
from cad_train.training.config import CADConfig
from cad_train.training.export import export
from cad_train.training.fit import fit

log = logging.getLogger(__name__)

# Ablation rows (paper, Table "ablation"): a model change against the preset (SAM over f = 4, CADLoss).
ABLATION = {
    "L1": {"head": "regression"},
    "CE": {"head": "classification"},
    "CADLoss": {},
    "Single": {"fusion": "single"},
    "Merge": {"fusion": "merge"},
    "Concat.": {"fusion": "concat"},
    "SAM-5": {},
    "SAM-9": {"num_history": 8},
}
OTHER_GROUP = {"A": "B", "B": "A"}


@dataclass(frozen=True)
class StudyRun:
    slug: str
    cfg: CADConfig
    groups: tuple[str, ...] = ("A", "B")  # whose labelled training frames it learns from
    unlabeled_group: str | None = None  # whose unlabelled sequences join: "A", or "A+B"
    labeled_fraction: float = 1.0
    data_key: dict = field(default_factory=dict)


def budget_config(base: CADConfig, epochs: int, max_samples: int | None, **model) -> CADConfig:
    train = base.train.model_copy(update={"epochs": epochs, "max_samples_per_epoch": max_samples})
    return CADConfig(
        **{**base.model_dump(), "model": {**base.model.model_dump(), **model}, "train": train.model_dump()}
    )


def ablation_runs(base: CADConfig, epochs: int, max_samples: int | None) -> dict[str, StudyRun]:
    """Row name -> run; rows with the same change share one run (CADLoss is SAM-5)."""
    runs = {}
    for row, change in ABLATION.items():
        slug = "ablation_" + ("_".join(f"{k}-{v}" for k, v in change.items()) or "preset")
        runs[row] = StudyRun(slug, budget_config(base, epochs, max_samples, **change))
    return runs


SEMI_ROWS = ("P_l", "P_l + P_u", "P_l + P_u + C_u")


def semi_runs(base: CADConfig, epochs: int, fraction: float) -> dict[tuple[str, str], StudyRun]:
    """(primary group, row) -> run, as the paper's semi-supervised table: the primary group's labelled
    share P_l alone, with the primary group's unlabelled sequences P_u, and with the comparison
    group's C_u as well."""
    cfg = budget_config(base, epochs, None)
    runs = {}
    for group in ("A", "B"):
        for row, unlabeled in zip(SEMI_ROWS, (None, group, f"{group}+{OTHER_GROUP[group]}"), strict=True):
            slug = f"semi_{group}_" + (f"unlabeled-{unlabeled}" if unlabeled else "labeled-only")
            runs[(group, row)] = StudyRun(slug, cfg, (group,), unlabeled, fraction)
    return runs


def run_refs(run: StudyRun, data: Path) -> tuple[list, list]:
    stride = run.cfg.train.frame_stride
    labeled = [r for g in run.groups for r in benchmark_refs(data, stride, split="train", group=g, labeled=True)]
    labeled = keep_labels(labeled, run.labeled_fraction, None, run.cfg.train.seed)
    groups = run.unlabeled_group.split("+") if run.unlabeled_group else []
    unlabeled = [r for g in groups for r in benchmark_refs(data, stride, split="train", group=g, labeled=False)]
    val = [r for g in run.groups for r in benchmark_refs(data, stride, split="val", group=g)]
    return labeled + unlabeled, val


def _summary(run: StudyRun) -> dict:
    return {
        "study": run.slug,
        "groups": list(run.groups),
        "unlabeled_group": run.unlabeled_group,
        "labeled_fraction": run.labeled_fraction,
    }


def _same_config(stored: dict, cfg: CADConfig) -> bool:
    try:
        return CADConfig(**stored) == cfg
    except ValueError:  # a config this version no longer reads: train again
        return False


def trained_model(run: StudyRun, data: Path, work: Path, device: str = "cpu") -> Path:
    """The exported model of a study run: reused when its config and data match, else trained."""
    path = work / "models" / f"{run.slug}.pt"
    if path.exists():
        meta = CADModel.load(path).meta
        # parsed, so that a file from before a setting was added (it has the default) still matches
        if _same_config(meta.config, run.cfg) and meta.training_data.get("study_run") == _summary(run):
            log.info("reusing %s", path)
            return path
    train, val = run_refs(run, data)
    log.info(
        "training %s: %d samples (%d labelled), %d validation",
        run.slug,
        len(train),
        sum(r.labeled for r in train),
        len(val),
    )
    folder = work / "runs" / run.slug
    resume = (folder / "config.yaml").exists() and CADConfig.load(folder / "config.yaml") == run.cfg
    if folder.exists() and not resume:
        shutil.rmtree(folder)  # a run of another configuration
    best = fit(run.cfg, train, val, folder, device, resume, data_summary={"study_run": _summary(run)})
    return export(best, path)


def train_all(
    data: Path, work: Path, base: CADConfig, epochs: int, max_samples: int | None, fraction: float, device: str = "cpu"
) -> dict[str, Path]:
    runs = {
        r.slug: r
        for r in [*ablation_runs(base, epochs, max_samples).values(), *semi_runs(base, epochs, fraction).values()]
    }
    return {slug: trained_model(run, data, work, device) for slug, run in runs.items()}


if __name__ == "__main__":  # prewarm the study models: python -m cad_train.reports.studies DATA WORK
    import sys

    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    out = train_all(Path(sys.argv[1]), Path(sys.argv[2]), CADConfig.load("config/cpu.yaml"), 8, 240, 0.25)
    print(json.dumps({k: str(v) for k, v in out.items()}, indent=1))
