"""A screen of candidates on the scorecard's gates that take seconds, before the full scorecard
takes minutes (docs/training.md, stop 49): benchmark v1, v2's VLS-128 street (stop 52), the
stairwell from 5 m, the real streets, the labelled real frames and SemanticKITTI, each model in
about 30 s on 2 cores. States of the long
run scatter on these by more than their noise (stop 48), so a soup is screened on them first.
"""

from __future__ import annotations

from pathlib import Path

from cad_train.evaluation.runner import evaluate
from cad_train.evaluation.session import dataset_selection
from cad_train.methods.registry import CADMethod
from cad_train.reports.real_section import KITTI, REAL
from cad_train.reports.score_cache import TEST_SPLITS
from cad_train.reports.scorecard import (
    CONFIGS,
    GATES,
    V2_ERRATA,
    Gate,
    format_cell,
    kitti_gates,
    real_gates,
    stairwell_gates,
    test_split,
    v1_gate,
)
from cad_train.sim.benchmark_set import generate_benchmark_set, load_benchmark_set

# v2's worst sensor for every model since stop 41: the gate a candidate that passed every other
# screened gate failed on at stop 52, 15 minutes into its scorecard. Its one sequence takes seconds.
VLS128 = "test_street_vls128"
VLS128_GATE = Gate("v2_vls128", "benchmark v2 test's VLS-128 street (its errata on), observable", True, 2.0)
SCREENED = ("v1_total", "v2_vls128", "stairwell_5m", "real_blocked", "real_blocked_first", "real_labelled",
            "real_labelled_first", "kitti_beyond")  # fmt: skip
HEADINGS = {"v1_total": "v1", "v2_vls128": "v2 VLS-128 street, observable", "stairwell_5m": "stairwell 5 m",
            "real_blocked": "real streets within 2 m",
            "real_blocked_first": "the same, first frame", "real_labelled": "labelled OS1-128",
            "real_labelled_first": "the same, first frame", "kitti_beyond": "SemanticKITTI beyond"}  # fmt: skip


def screen_scores(
    model_path: Path, v1: Path, real: Path = REAL, kitti: Path = KITTI, vls128: Path | None = None
) -> dict[str, float]:
    """The screened gates of one exported model (v1's test split generated into `v1`, v2's VLS-128
    street into `vls128` where given)."""
    method = CADMethod(model_path)
    scores = {**v1_gate(method, v1), **stairwell_gates(method.model, (5.0,)), **real_gates(method, real),
              **kitti_gates(method, kitti)}  # fmt: skip
    if vls128 is not None:
        scores.update(vls128_gate(method, vls128))
    return {key: scores[key] for key in SCREENED if key in scores}


def vls128_gate(method: CADMethod, folder: Path) -> dict[str, float]:
    """The observable accuracy on v2's VLS-128 street (generated into `folder`, vls128_split)."""
    scores = evaluate(method, dataset_selection(folder, "test", None, 1)).scores
    return {VLS128_GATE.key: 100.0 * float(scores["observable_accuracy"])}


def vls128_split(data: Path) -> Path:
    """v2's VLS-128 street with v2's errata, as the scorecard's v2 gates see it, generated into
    DATA/v2_vls128 once."""
    spec = load_benchmark_set(CONFIGS / TEST_SPLITS["v2"]).subset(split="test", only=[VLS128])
    generate_benchmark_set(spec.with_effects(**V2_ERRATA), data / "v2_vls128")
    return data / "v2_vls128"


def v1_split(data: Path) -> Path:
    """Benchmark v1's test split, generated into DATA/v1_test once (as the scorecard keeps it)."""
    return test_split(CONFIGS / TEST_SPLITS["v1"], data / "v1_test")


def screen_table(rows: dict[str, dict[str, float]], reference: str) -> str:
    """One row per model, the reference first; a gate that regresses beyond its noise against the
    reference in bold, and each row's sum of changes in noise units."""
    gates = {gate.key: gate for gate in (*GATES, VLS128_GATE)}
    keys = [key for key in SCREENED if any(key in row for row in rows.values())]
    lines = ["| model | " + " | ".join(HEADINGS[k] for k in keys) + " | change (noise units) |",
             "|---" * (len(keys) + 2) + "|"]  # fmt: skip
    base = rows[reference]
    for name in [reference, *(n for n in rows if n != reference)]:
        cells, total = [], 0.0
        for key in keys:
            gate, value = gates[key], rows[name].get(key)
            cell = format_cell(value, gate.unit)
            if name != reference and value is not None and key in base:
                units = ((value - base[key]) if gate.higher_is_better else (base[key] - value)) / gate.noise
                total += units
                cell = f"**{cell}**" if units < -1.0 else cell
            cells.append(cell)
        change = "reference" if name == reference else f"{total:+.1f}"
        lines.append(f"| {name} | " + " | ".join(cells) + f" | {change} |")
    return "\n".join(lines)
