"""Markdown tables of cad-eval results: the comparison cad-eval prints and docs/results.md shows."""

from __future__ import annotations

CATEGORIES = ("thin", "dynamic", "negative", "other", "free")  # cad_train.data.labels, headline order


def _pct(scores: dict, key: str) -> str:
    return f"{100 * scores[key]:.2f}" if key in scores else "-"


def _m(scores: dict, key: str, digits: int = 3) -> str:
    value = scores.get(key)
    return "-" if value is None or value != value else f"{value:.{digits}f}"


def ihd_cell(scores: dict) -> str:
    return f"{scores['ihd_count']} ({100 * scores['ihd_ratio']:.2f}%)" if "ihd_count" in scores else "-"


def comparison_table(rows: list[dict]) -> str:
    """One row per method (EvalResult.as_dict()): accuracy in total, on observable directions
    (cad_train.data.observability) and per category, MAE, Worst-K, IHD, latency."""
    head = (
        "| method | total | observable | " + " | ".join(CATEGORIES) + " | MAE (m) | MAE correct (m) | Worst-5 "
        "| Worst-20 | IHD n (ratio) | conf. | ms/frame |"
    )
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in rows:
        cats = " | ".join(_pct(r, f"{c}_accuracy") for c in CATEGORIES)
        lines.append(
            f"| {r['method']} | {_pct(r, 'total_accuracy')} | {_pct(r, 'observable_accuracy')} | {cats} | "
            f"{_m(r, 'total_mae')} | "
            f"{_m(r, 'total_mae_correct')} | {_m(r, 'worst_5', 2)} | {_m(r, 'worst_20', 2)} | {ihd_cell(r)} | "
            f"{_m(r, 'confidence')} | {_m(r, 'latency_ms_median', 1)} |"
        )
    return "\n".join(lines)


def breakdown_table(results) -> str:
    """Per sensor and per scenario: the share of observable directions (the ceiling of every method),
    then each method's total and observable accuracy (%) and MAE (m)."""
    keys = sorted({k for r in results for k in r.breakdown}, key=lambda k: (not k.startswith("sensor"), k))
    if not keys:
        return ""
    head = (
        "| group | frames | observable | "
        + " | ".join(f"{r.method} acc. | {r.method} obs. acc. | {r.method} MAE" for r in results)
        + " |"
    )
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for key in keys:
        first = next(r.breakdown[key] for r in results if key in r.breakdown)
        cells = " | ".join(
            " | ".join((_pct(g, "total_accuracy"), _pct(g, "observable_accuracy"), _m(g, "total_mae")))
            for g in (r.breakdown.get(key, {}) for r in results)
        )
        lines.append(f"| {key} | {first.get('frames', '-')} | {_pct(first, 'observable_share')} | {cells} |")
    return "\n".join(lines)


def paper_style_table(rows: list[dict], quoted: list[dict] | None = None) -> str:
    """The paper's table shape: accuracy (%) and MAE over correct directions (m) per category."""
    names = ("thin", "dynamic", "negative", "other", "total")
    head = "| method | " + " | ".join(f"{n} acc. | {n} MAE" for n in names) + " |"
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in [*rows, *(quoted or [])]:
        cells = " | ".join(f"{_pct(r, f'{n}_accuracy')} | {_m(r, f'{n}_mae_correct')}" for n in names)
        lines.append(f"| {r['method']} | {cells} |")
    return "\n".join(lines)
