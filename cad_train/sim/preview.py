"""Top-view picture of a frame: points, the ground-truth CAD border and what ends each direction."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from cad_layer.grid import GridSpec, ray_angles
from cad_train.data.labels import CATEGORY_NAMES  # noqa: E402

CATEGORY_COLOURS = {
    "free": "#2ca02c",
    "thin": "#d62728",
    "dynamic": "#ff7f0e",
    "negative": "#9467bd",
    "other": "#1f77b4",
}


def draw_frame(
    ax,
    points: np.ndarray,
    depths: np.ndarray,
    categories: np.ndarray,
    radius: float,
    title: str = "",
    extra_borders: dict[str, np.ndarray] | None = None,
) -> None:
    """Points by height (grey), the border coloured by category, optional other borders as lines."""
    n = len(depths)
    angles = ray_angles(n)
    near = np.hypot(points[:, 0], points[:, 1]) < radius * 1.35
    p = points[near]
    ax.scatter(p[:, 0], p[:, 1], s=1.0, c=p[:, 2], cmap="Greys_r", vmin=-2.5, vmax=2.5, linewidths=0, rasterized=True)
    ax.add_patch(plt.Circle((0, 0), radius, fill=False, ls=":", lw=0.8, color="0.5"))
    for name, code in zip(CATEGORY_NAMES, range(len(CATEGORY_NAMES)), strict=True):
        sel = categories == code
        ax.scatter(
            depths[sel] * np.cos(angles[sel]),
            depths[sel] * np.sin(angles[sel]),
            s=5,
            color=CATEGORY_COLOURS[name],
            label=f"{name} ({sel.sum()})",
            zorder=3,
        )
    for label, border in (extra_borders or {}).items():
        ax.plot(
            *np.column_stack([border * np.cos(angles), border * np.sin(angles)])[np.r_[:n, 0]].T,
            lw=1,
            label=label,
            zorder=4,
        )
    ax.plot([0, 1.5], [0, 0], color="k", lw=2)  # the sensor's x axis
    ax.set_aspect("equal")
    ax.set_xlim(-radius * 1.35, radius * 1.35)
    ax.set_ylim(-radius * 1.35, radius * 1.35)
    ax.set_title(title, fontsize=9)
    ax.legend(loc="lower left", fontsize=6, markerscale=2, framealpha=0.8)


def load_frame(sequence_dir: Path, frame: int, num_directions: int):
    from cad_train.data.labels import read_depths

    name = f"{frame:06d}"
    frames = len(list((sequence_dir / "velodyne").glob("*.bin")))
    if not (sequence_dir / "velodyne" / f"{name}.bin").exists():
        raise ValueError(f"{sequence_dir}: no frame {frame}: the sequence has {frames} frames (0 to {frames - 1})")
    points = np.fromfile(sequence_dir / "velodyne" / f"{name}.bin", dtype="<f4").reshape(-1, 4)
    depths = read_depths(sequence_dir / "cad" / f"{name}.data", num_directions)
    categories = np.fromfile(sequence_dir / "cad" / f"{name}.category", dtype=np.uint8)
    return points, depths, categories


def preview(sequence_dir: str | Path, frames: list[int], out: str | Path, grid: GridSpec, title: str = "") -> Path:
    sequence_dir = Path(sequence_dir)
    fig, axes = plt.subplots(1, len(frames), figsize=(5.2 * len(frames), 5.4), squeeze=False)
    for ax, frame in zip(axes[0], frames, strict=True):
        points, depths, categories = load_frame(sequence_dir, frame, grid.num_directions)
        draw_frame(ax, points, depths, categories, grid.radius, f"{title} frame {frame}".strip())
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return Path(out)
