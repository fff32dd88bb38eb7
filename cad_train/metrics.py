"""CAD metrics (paper, Experiments; design.md): accuracy, MAE, MAE over correct directions and
confidence, in total and per category. Accumulated over frames, then summarised."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from cad_layer.labels import CATEGORY_NAMES

CORRECT_WITHIN = 0.5  # m: a direction is correct when |prediction - truth| <= 0.5 m


@dataclass
class MetricAccumulator:
    errors: list[np.ndarray] = field(default_factory=list)
    categories: list[np.ndarray] = field(default_factory=list)
    confidences: list[np.ndarray] = field(default_factory=list)

    def add(
        self, predicted: np.ndarray, truth: np.ndarray, categories: np.ndarray, confidence: np.ndarray | None = None
    ) -> None:
        """One frame (or a batch of frames, (B, N_phi)) of depths in metres."""
        predicted, truth = np.atleast_2d(predicted), np.atleast_2d(truth)
        self.errors.append(np.abs(predicted - truth).reshape(-1))
        self.categories.append(np.broadcast_to(np.atleast_2d(categories), truth.shape).reshape(-1))
        if confidence is not None:
            self.confidences.append(np.atleast_2d(confidence).reshape(-1))

    def summary(self) -> dict[str, float]:
        if not self.errors:
            raise ValueError("no frames were scored")
        errors, categories = np.concatenate(self.errors), np.concatenate(self.categories)
        out = _scores(errors, "total")
        for code, name in enumerate(CATEGORY_NAMES):
            if (categories == code).any():
                out.update(_scores(errors[categories == code], name))
        if self.confidences:
            out["confidence"] = float(np.concatenate(self.confidences).mean())
        return out


def _scores(errors: np.ndarray, name: str) -> dict[str, float]:
    correct = errors <= CORRECT_WITHIN
    return {
        f"{name}_accuracy": float(correct.mean()),
        f"{name}_mae": float(errors.mean()),
        f"{name}_mae_correct": float(errors[correct].mean()) if correct.any() else float("nan"),
        f"{name}_count": int(errors.size),
    }


def markdown_table(scores: dict[str, float]) -> str:
    """The per-category table of a summary(), as `cad-train evaluate` and the demo print it."""
    lines = ["| category | directions | accuracy | MAE (m) | MAE correct (m) |", "|---|---|---|---|---|"]
    for name in ("total", *CATEGORY_NAMES):
        if f"{name}_count" in scores:
            lines.append(
                f"| {name} | {scores[name + '_count']} | {100 * scores[name + '_accuracy']:.2f}% | "
                f"{scores[name + '_mae']:.3f} | {scores[name + '_mae_correct']:.3f} |"
            )
    if "confidence" in scores:
        lines.append(f"mean confidence: {scores['confidence']:.3f}")
    return "\n".join(lines)
