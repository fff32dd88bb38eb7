"""Side by side: a real scan and a synthetic street frame of the same sensor at the same height, in
the numbers a network sees (points within R, ring spacing, blind zone, ground returns near the robot,
elevation and intensity distributions). With SemanticKITTI labels the ground is the labelled ground;
without, the points within 0.2 m of the flat ground below the sensor (both sides alike)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from cad_train.sim.generate import SequenceConfig, frame_stream  # noqa: E402

GROUND_CLASSES = (40, 44, 48, 49, 60, 72)  # road, parking, sidewalk, other-ground, lane-marking, terrain


def synthetic_config(sensor: str = "hdl64", sensor_height: float = 1.73) -> SequenceConfig:
    """A street seen from the road by `sensor` at `sensor_height` (the real scans are street scenes)."""
    return SequenceConfig(
        scenario="street",
        seed=7,
        frames=1,
        sensor=sensor,
        vehicle="car",
        sensor_height=sensor_height,
        start_time=2.0,
        params={"ego_on": "road", "ego_speed": 8.0, "parked_cars": 10, "clear_ego_track": True},
    )


def frame_stats(points: np.ndarray, labels: np.ndarray | None, height: float, radius: float = 15.0) -> dict:
    r = np.hypot(points[:, 0], points[:, 1])
    elevation = np.degrees(np.arctan2(points[:, 2], r))
    if labels is not None:
        ground = np.isin(labels & 0xFFFF, GROUND_CLASSES)
    else:
        ground = np.abs(points[:, 2] + height) < 0.2
    stats = {
        "points": len(points),
        f"points within {radius:g} m": int((r < radius).sum()),
        "share within 15 m": float((r < radius).mean()),
        "elevation span (deg)": f"{elevation.min():.1f} .. {elevation.max():.1f}",
        "intensity p10 / p50 / p90": "/".join(f"{q:.2f}" for q in np.quantile(points[:, 3], [0.1, 0.5, 0.9])),
        "ground returns within 5 m": int((ground & (r < 5)).sum()),
        "ground returns within 10 m": int((ground & (r < 10)).sum()),
        "returns 0.2-2 m above the ground within 3 m (own body or beside it)": int(
            ((points[:, 2] + height > 0.2) & (points[:, 2] + height < 2.0) & (r < 3)).sum()
        ),
    }
    if ground.any():
        near = ground & (r > 5) & (r < 15)
        stats["ground blind zone: 1st percentile of ground range (m)"] = float(np.quantile(r[ground], 0.01))
        stats["ground share within 15 m"] = float(ground[r < radius].mean())
        stats["off-ground share within 15 m"] = float((~ground)[r < radius].mean())
        # Ring spacing: the radial gap between neighbouring rings on the ground, 5-15 m ahead.
        rings = np.sort(r[near & (np.abs(np.arctan2(points[:, 1], points[:, 0])) < 0.2)])
        gaps = np.diff(rings)
        stats["ring gap on ground 5-15 m (median, m)"] = float(np.median(gaps[gaps > 0.05])) if len(gaps) else 0.0
        ground_z = points[near, 2]
        stats["ground z spread 5-15 m (IQR, m)"] = float(np.subtract(*np.quantile(ground_z, [0.75, 0.25])))
    return stats


def synthetic_frame(config: SequenceConfig | None = None):
    _, _, _, scan, depths, categories = next(frame_stream(config or synthetic_config()))
    return scan.points, scan.label, depths, categories


def compare(
    real_bin: Path, real_label: Path | None, out_png: Path, sensor: str = "hdl64", sensor_height: float = 1.73
) -> tuple[dict, dict]:
    real = np.fromfile(real_bin, dtype=np.float32).reshape(-1, 4)
    labels = np.fromfile(real_label, dtype=np.uint32) if real_label and real_label.exists() else None
    synthetic, synthetic_labels, _, _ = synthetic_frame(synthetic_config(sensor, sensor_height))
    real_stats = frame_stats(real, labels, sensor_height)
    # The synthetic side uses the same ground rule as the real one, labels or flat ground.
    synthetic_stats = frame_stats(synthetic, synthetic_labels if labels is not None else None, sensor_height)
    _figure(
        real,
        synthetic,
        out_png,
        f"real scan ({real_bin.parent.name})",
        f"cad-sim street, {sensor} at {sensor_height:g} m",
    )
    return real_stats, synthetic_stats


def _figure(real: np.ndarray, synthetic: np.ndarray, out_png: Path, real_title: str, synthetic_title: str) -> None:
    fig, axes = plt.subplots(2, 3, figsize=(15, 9.5))
    for ax, points, title in (
        (axes[0, 0], real, real_title),
        (axes[0, 1], synthetic, synthetic_title),
    ):
        r = np.hypot(points[:, 0], points[:, 1])
        p = points[r < 20]
        ax.scatter(p[:, 0], p[:, 1], s=0.3, c=p[:, 2], cmap="viridis", linewidths=0, rasterized=True)
        ax.add_patch(plt.Circle((0, 0), 15, fill=False, ls=":", color="0.4"))
        ax.set_aspect("equal"), ax.set_xlim(-20, 20), ax.set_ylim(-20, 20), ax.set_title(f"{title}: points within 20 m")
    bins = np.linspace(0, 40, 81)
    for points, label in ((real, "real"), (synthetic, "synthetic")):
        r = np.hypot(points[:, 0], points[:, 1])
        axes[0, 2].hist(r, bins, histtype="step", label=label, density=True)
        scale = max(float(points[:, 3].max()), 1e-6)  # makes differ in scale: compare shapes
        axes[1, 0].hist(points[:, 3] / scale, np.linspace(0, 1, 51), histtype="step", label=label, density=True)
        axes[1, 1].hist(
            np.degrees(np.arctan2(points[:, 2], r)),
            np.linspace(-46, 46, 185),
            histtype="step",
            label=label,
            density=True,
        )
        near = r < 15
        axes[1, 2].hist(points[near, 2], np.linspace(-2.5, 3, 56), histtype="step", label=label, density=True)
    for ax, title in (
        (axes[0, 2], "horizontal range (m)"),
        (axes[1, 0], "intensity / its maximum"),
        (axes[1, 1], "elevation angle (deg)"),
        (axes[1, 2], "height z within 15 m (m)"),
    ):
        ax.set_title(title), ax.legend()
    fig.tight_layout()
    fig.savefig(out_png, dpi=90)
    plt.close(fig)


def _cell(value) -> str:
    return f"{value:.3f}" if isinstance(value, float) else str(value)


def markdown_table(real: dict, synthetic: dict) -> str:
    rows = ["| measure | real scan | synthetic |", "|---|---|---|"]
    rows += [f"| {key} | {_cell(value)} | {_cell(synthetic.get(key, ''))} |" for key, value in real.items()]
    return "\n".join(rows)
