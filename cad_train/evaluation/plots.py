"""cad-eval --plots: accuracy by category, one frame's borders from above, error against range."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from cad_train.data.labels import CATEGORY_NAMES  # noqa: E402
from cad_train.sim.preview import draw_frame  # noqa: E402


def accuracy_by_category(results, out: Path) -> Path:
    names = [n for n in ("total", *CATEGORY_NAMES) if any(f"{n}_accuracy" in r.scores for r in results)]
    width = 0.8 / len(results)
    fig, ax = plt.subplots(figsize=(1.4 * len(names) + 2, 3.6))
    for k, result in enumerate(results):
        values = [100 * result.scores.get(f"{n}_accuracy", np.nan) for n in names]
        ax.bar(np.arange(len(names)) + (k - (len(results) - 1) / 2) * width, values, width, label=result.method)
    ax.set_xticks(np.arange(len(names)), names)
    ax.set_ylabel("accuracy (|error| <= 0.5 m), %")
    ax.set_ylim(0, 100)
    ax.grid(axis="y", alpha=0.3)
    ax.legend(fontsize=7, loc="lower left")
    return _save(fig, out)


def error_by_range(results, out: Path, radius: float, bins: int = 15) -> Path:
    edges = np.linspace(0, radius, bins + 1)
    fig, ax = plt.subplots(figsize=(6, 3.6))
    for result in results:
        truth = np.concatenate([r.truth for r in result.records])
        error = np.abs(np.concatenate([r.depths for r in result.records]) - truth)
        which = np.clip(np.digitize(truth, edges) - 1, 0, bins - 1)
        mean = [error[which == b].mean() if (which == b).any() else np.nan for b in range(bins)]
        ax.plot((edges[:-1] + edges[1:]) / 2, mean, marker="o", ms=3, label=result.method)
    ax.set_xlabel("ground-truth accessible depth (m)")
    ax.set_ylabel("mean |error| (m)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    return _save(fig, out)


def frame_top_view(results, points: np.ndarray, out: Path, radius: float) -> Path:
    """The middle scored frame of the first method: truth as dots by category, every method a line."""
    first = results[0].records[len(results[0].records) // 2]
    borders = {}
    for result in results:
        match = [r for r in result.records if r.key == first.key]
        if match and len(match[0].depths) == len(first.truth):
            borders[result.method] = match[0].depths
    fig, ax = plt.subplots(figsize=(6.5, 6.5))
    draw_frame(ax, points, first.truth, first.categories, radius, f"{first.key}: ground truth (dots)", borders)
    return _save(fig, out)


def _save(fig, out: Path) -> Path:
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return out
