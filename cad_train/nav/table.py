"""The paper's navigation table from closed-loop runs: every scenario, mode, method and seed.

Each run's summary is written to OUT/runs/<scenario>_<mode>_<method>_<seed>.json as soon as it
ends, so a table that was stopped continues where it stopped (and a crashed run stays in it as
crashed). The markdown puts the paper's figures (real SCOUT, VLP-16, TEB) beside ours.
"""

from __future__ import annotations

import hashlib
import json
import logging
from collections.abc import Callable
from pathlib import Path

import numpy as np

from cad_train.nav.contact import KINDS
from cad_train.nav.loop import OUTCOMES, run
from cad_train.nav.perception import LABELS, MODEL_METHODS, make_perception, model_path
from cad_train.nav.scenarios import MODES, build_scenario

log = logging.getLogger(__name__)

# The paper's Table (real-world navigation): success static/dynamic, collisions ped / neg / other as
# "collisions / failed runs" static and dynamic, average speed static/dynamic. '-' where not given.
PAPER = {
    "driveway": {
        "Autoware": ("83.3%", "50.0%", "2/2", "4/6", "-", "-", "0/2", "2/6", "0.91", "0.80"),
        "STVL": ("66.7%", "50.0%", "0/4", "2/6", "-", "-", "4/4", "4/6", "0.79", "0.72"),
        "CAD (paper)": ("100%", "100%", "0/0", "0/0", "-", "-", "0/0", "0/0", "0.95", "0.82"),
    },
    "sidewalk": {
        "Autoware": ("0.00%", "0.00%", "0/12", "3/12", "0/12", "0/12", "12/12", "9/12", "-", "-"),
        "STVL": ("66.7%", "16.7%", "0/4", "1/10", "4/4", "9/10", "0/4", "0/10", "0.84", "0.67"),
        "CAD (paper)": ("100%", "100%", "0/0", "0/0", "0/0", "0/0", "0/0", "0/0", "0.90", "0.78"),
    },
    "corridor": {
        "Autoware": ("83.3%", "33.3%", "0/2", "5/8", "-", "-", "2/2", "3/8", "0.91", "0.82"),
        "STVL": ("100%", "66.7%", "0/0", "4/4", "-", "-", "0/0", "0/4", "0.85", "0.65"),
        "CAD (paper)": ("100%", "100%", "0/0", "0/0", "-", "-", "0/0", "0/0", "0.99", "0.88"),
    },
    "stairhall": {
        "Autoware": ("83.3%", "58.3%", "2/2", "2/5", "0/2", "0/5", "0/2", "3/5", "0.89", "0.85"),
        "STVL": ("58.3%", "50.0%", "0/5", "0/6", "4/5", "4/6", "1/5", "2/6", "0.76", "0.63"),
        "CAD (paper)": ("100%", "100%", "0/0", "0/0", "0/0", "0/0", "0/0", "0/0", "0.95", "0.84"),
    },
}


def run_file(out: Path, scenario: str, mode: str, method: str, seed: int) -> Path:
    return out / "runs" / f"{scenario}_{mode}_{method}_{seed}.json"


def model_identity(method: str, model: Path | None) -> str | None:
    """The sha256 of the model file a CAD method drives with (None for the model-free methods), so
    that a table continued with another model reruns its CAD runs instead of reusing them."""
    if method not in MODEL_METHODS:
        return None
    path = model_path(model)
    return hashlib.sha256(path.read_bytes()).hexdigest() if path.is_file() else None


def _reusable(path: Path, identity: str | None) -> dict | None:
    if not path.is_file():
        return None
    summary = json.loads(path.read_text())
    if summary.get("model_sha256") != identity:
        log.info("%s was driven by another model; running it again", path.name)
        return None
    return summary


def run_all(
    out: Path,
    scenarios: list[str],
    methods: list[str],
    seeds: list[int],
    model: Path | None = None,
    on_run: Callable[[dict], None] | None = None,
) -> tuple[list[dict], dict]:
    """Every run (skipping those already on disk, CAD runs only where the same model drove them);
    returns the summaries and, per scenario and mode, the results this invocation ran."""
    summaries, fresh = [], {}
    perceptions = {}
    identities = {method: model_identity(method, model) for method in methods}
    for scenario in scenarios:
        for mode in MODES:
            for seed in seeds:
                for method in methods:
                    path = run_file(out, scenario, mode, method, seed)
                    summary = _reusable(path, identities[method])
                    if summary is None:
                        if method not in perceptions or method == "stvl":  # the voxel map is per run
                            perceptions[method] = make_perception(method, model)
                        # A fresh world per run: the walkers' phases, which yielding shifts, start equal.
                        result = run(build_scenario(scenario, mode, seed), perceptions[method])
                        summary = result.summary() | {"model_sha256": identities[method]}
                        path.parent.mkdir(parents=True, exist_ok=True)
                        path.write_text(json.dumps(summary, indent=1))
                        np.save(path.with_suffix(".npy"), result.trajectory)
                        fresh.setdefault((scenario, mode), {}).setdefault(method, []).append(result)
                    summaries.append(summary)
                    if on_run:
                        on_run(summary)
    return summaries, fresh


def _cell(runs: list[dict], kind: str) -> str:
    failed = [r for r in runs if r["outcome"] != "success"]
    hits = sum(r["collision"] == kind for r in runs)
    return f"{hits}/{len(failed)}"


def aggregate(summaries: list[dict], scenario: str, mode: str, method: str) -> dict:
    runs = [s for s in summaries if (s["scenario"], s["mode"], s["method"]) == (scenario, mode, method)]
    ok = [r for r in runs if r["outcome"] == "success"]
    compute = [r["compute_ms_median"] for r in runs if r["compute_ms_median"] is not None]
    return {
        "runs": len(runs),
        **{outcome: sum(r["outcome"] == outcome for r in runs) for outcome in OUTCOMES},
        "success_rate": 100.0 * len(ok) / len(runs) if runs else float("nan"),
        **{kind: _cell(runs, kind) for kind in KINDS},
        "speed": float(np.mean([r["speed_mps"] for r in ok])) if ok else float("nan"),
        "ms": float(np.median(compute)) if compute else float("nan"),
    }


# The paper's columns; ours add how the other runs ended and the method's time.
COLUMNS = ("scenario", "method", "success static", "success dynamic", "ped. static", "ped. dynamic", "neg. static",
           "neg. dynamic", "other static", "other dynamic", "speed static", "speed dynamic")  # fmt: skip


def _header(columns: tuple[str, ...]) -> list[str]:
    return ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]


def markdown(summaries: list[dict], scenarios: list[str], methods: list[str]) -> str:
    lines = _header((*COLUMNS, "stuck / timeout / crashed", "ms per frame"))
    for scenario in scenarios:
        for method in methods:
            a = {mode: aggregate(summaries, scenario, mode, method) for mode in MODES}
            if not any(a[m]["runs"] for m in MODES):
                continue
            speed = ["-" if np.isnan(a[m]["speed"]) else f"{a[m]['speed']:.2f}" for m in MODES]
            ended = "; ".join(f"{a[m]['stuck']}/{a[m]['timeout']}/{a[m]['crashed']}" for m in MODES)
            lines.append(
                f"| {scenario} | {LABELS.get(method, method)} "
                f"| {a['static']['success_rate']:.0f}% ({a['static']['runs']}) | {a['dynamic']['success_rate']:.0f}% "
                f"({a['dynamic']['runs']}) | {a['static']['pedestrian']} | {a['dynamic']['pedestrian']} "
                f"| {a['static']['negative']} | {a['dynamic']['negative']} | {a['static']['other']} "
                f"| {a['dynamic']['other']} | {speed[0]} | {speed[1]} "
                f"| {ended} "
                f"| {np.nanmedian([a[m]['ms'] for m in MODES]):.1f} |"
            )
    return "\n".join(lines)


def paper_markdown(scenarios: list[str]) -> str:
    lines = _header(COLUMNS)
    for scenario in scenarios:
        for method, row in PAPER[scenario].items():
            lines.append(f"| {scenario} | {method} | " + " | ".join(row) + " |")
    return "\n".join(lines)


def totals(summaries: list[dict], methods: list[str]) -> dict[str, dict]:
    out = {}
    for method in methods:
        runs = [s for s in summaries if s["method"] == method]
        out[method] = {
            "runs": len(runs),
            "success": sum(r["outcome"] == "success" for r in runs),
            "collisions": sum(r["outcome"] == "collision" for r in runs),
            **{kind: sum(r["collision"] == kind for r in runs) for kind in KINDS},
        }
    return out
