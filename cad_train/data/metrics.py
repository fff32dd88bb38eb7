"""CAD metrics (paper, Experiments; design.md): accuracy, MAE, MAE over correct directions and
confidence, in total and per category; Worst-K; IHD. Accumulated over frames, then summarised."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from cad_train.data.labels import CATEGORY_NAMES

CORRECT_WITHIN = 0.5  # m: a direction is correct when |prediction - truth| <= 0.5 m
WORST_K = (5, 20)


@dataclass
class MetricAccumulator:
    errors: list[np.ndarray] = field(default_factory=list)
    categories: list[np.ndarray] = field(default_factory=list)
    confidences: list[np.ndarray] = field(default_factory=list)
    worst: dict[int, list[float]] = field(default_factory=lambda: {k: [] for k in WORST_K})
    observable: list[np.ndarray] = field(default_factory=list)
    ihd_count: int = 0
    ihd_directions: int = 0

    def add(
        self,
        predicted: np.ndarray,
        truth: np.ndarray,
        categories: np.ndarray,
        confidence: np.ndarray | None = None,
        observable: np.ndarray | None = None,
    ) -> None:
        """One frame (or a batch of frames, (B, N_phi)) of depths in metres; `observable`: which
        borders the frames show (cad_train.data.observability), given for every frame or none."""
        predicted, truth = np.atleast_2d(predicted), np.atleast_2d(truth)
        errors = np.abs(predicted - truth)
        if (observable is None) != (not self.observable) and self.errors:
            raise ValueError("observable must be given for every frame or for none")
        if observable is not None:
            self.observable.append(np.broadcast_to(np.atleast_2d(observable), truth.shape).reshape(-1))
        self.errors.append(errors.reshape(-1))
        ranked = -np.sort(-errors, axis=1)
        for k in self.worst:
            self.worst[k] += ranked[:, :k].mean(axis=1).tolist()
        self.categories.append(np.broadcast_to(np.atleast_2d(categories), truth.shape).reshape(-1))
        if confidence is not None:
            self.confidences.append(np.atleast_2d(confidence).reshape(-1))

    def add_ihd(self, hits: int, directions: int) -> None:
        """One frame's IHD: wrong predictions at historical dynamic points, directions that have any."""
        self.ihd_count += hits
        self.ihd_directions += directions

    def summary(self) -> dict[str, float]:
        if not self.errors:
            raise ValueError("no frames were scored")
        errors, categories = np.concatenate(self.errors), np.concatenate(self.categories)
        out = _scores(errors, "total")
        for code, name in enumerate(CATEGORY_NAMES):
            if (categories == code).any():
                out.update(_scores(errors[categories == code], name))
        if self.observable:
            observable = np.concatenate(self.observable)
            out["observable_share"] = float(observable.mean())
            if observable.any():
                out.update(_scores(errors[observable], "observable"))
        if self.confidences:
            out["confidence"] = float(np.concatenate(self.confidences).mean())
        for k, values in self.worst.items():
            out[f"worst_{k}"] = float(np.mean(values))
        out["frames"] = len(self.worst[WORST_K[0]])
        if self.ihd_directions:
            out["ihd_count"] = self.ihd_count
            out["ihd_ratio"] = self.ihd_count / self.ihd_directions
        return out


def ihd_hits(predicted: np.ndarray, truth: np.ndarray, directions: np.ndarray, ranges: np.ndarray) -> tuple[int, int]:
    """IHD of one frame (paper, Experiments): historical points of dynamic objects, given by their
    direction index and range in the current frame, against a prediction.

    Returns (directions whose prediction is wrong, |error| > 0.5 m, and stops within 0.5 m of such a
    point; directions where such points appear). Historical points where the object still is are
    not counted, since a prediction that stops there is correct."""
    if directions.size == 0:
        return 0, 0
    wrong = np.abs(predicted - truth) > CORRECT_WITHIN
    at_point = np.abs(predicted[directions] - ranges) <= CORRECT_WITHIN
    hit_directions = np.unique(directions[at_point & wrong[directions]])
    return int(hit_directions.size), int(np.unique(directions).size)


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
