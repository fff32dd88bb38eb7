"""`cad-nav table`'s section of docs/results.md: our table, the paper's beside it, the plots.

Everything is rebuilt from the run files (OUT/runs/*.json and their trajectories), so the figures
and the text always show the same runs, and a table that was stopped and resumed is whole.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from cad_train.common.doc_sections import markers, replace_section
from cad_train.nav.contact import Contact
from cad_train.nav.perception import LABELS
from cad_train.nav.plots import scenario_figure
from cad_train.nav.scenarios import MODES, build_scenario
from cad_train.nav.table import markdown, paper_markdown, run_file, totals
from cad_train.nav.terrain import Terrain

SECTION = "navigation"


class Trace:
    """A finished run as the plots need it, read back from its files."""

    def __init__(self, summary: dict, trajectory: np.ndarray):
        self.outcome = summary["outcome"]
        self.trajectory = trajectory
        at = summary.get("collision_at")
        self.contact = Contact(summary["collision"], at[0], at[1], summary["collided_with"]) if at else None


def load_trace(out: Path, summary: dict) -> Trace:
    path = run_file(out, summary["scenario"], summary["mode"], summary["method"], summary["seed"])
    trajectory = np.load(path.with_suffix(".npy")) if path.with_suffix(".npy").is_file() else np.zeros((0, 4))
    return Trace(summary, trajectory)


def shown_seed(summaries: list[dict], scenario: str, mode: str) -> int:
    """The seed a figure shows: the first in which some method failed (the informative one)."""
    runs = [s for s in summaries if (s["scenario"], s["mode"]) == (scenario, mode)]
    seeds = sorted({s["seed"] for s in runs})
    failed = [s for s in seeds if any(r["seed"] == s and r["outcome"] != "success" for r in runs)]
    return (failed or seeds)[0]


def figures(out: Path, summaries: list[dict], scenarios: list[str], methods: list[str], folder: Path) -> list[Path]:
    paths = []
    for scenario in scenarios:
        for mode in MODES:
            if not any((s["scenario"], s["mode"]) == (scenario, mode) for s in summaries):
                continue
            seed = shown_seed(summaries, scenario, mode)
            built = build_scenario(scenario, mode, seed)
            terrain = Terrain.of(built.world, built.vehicle, around=built.route)
            runs = {
                m: [load_trace(out, s) for s in summaries
                    if (s["scenario"], s["mode"], s["method"], s["seed"]) == (scenario, mode, m, seed)]
                for m in methods
            }  # fmt: skip
            title = f"{scenario} seed {seed}"
            paths.append(scenario_figure(title, mode, terrain, built.route, runs, LABELS,
                                         folder / f"{scenario}_{mode}.png"))  # fmt: skip
    return paths


def section(
    summaries: list[dict],
    scenarios: list[str],
    methods: list[str],
    seeds: list[int],
    command: str,
    figure_paths: list[Path],
    docs: Path,
    animation: Path | None,
    timing: tuple[int, float],
) -> str:
    """The section; `timing` is (runs this invocation ran, its minutes): a resumed table says so."""
    begin, end = markers(SECTION)
    total = totals(summaries, methods)
    lines = [
        begin,
        "## Closed-loop navigation (the paper's real-UGV table, simulated)",
        "",
        "```",
        command,
        "```",
        "",
        f"{len(seeds)} seeded runs per scenario, mode and method ({len(summaries)} runs; {_timing(*timing)}). "
        "A SCOUT-like UGV (0.9 x 0.7 m, at most 1.0 m/s) with a VLP-16 at 0.8 m, simulated "
        "every 0.1 s from its true pose; odometry with drift; a route that knows no obstacle (in the stair hall "
        "it runs over the stairwell, as a 2D map's would); static obstacles dropped on it, and in the dynamic "
        "mode pedestrians crossing it and walking along it towards the robot (each waits while the robot is in "
        "their way, then steps aside). Each method's costmap reaches a trajectory-rollout planner with a wavefront "
        "on the costmap window, which tracks moving blobs on the costmap and keeps clear of where they are going, "
        "after the method's real compute time here (docs/navigation.md). Cells are "
        "`collisions of that kind / runs that failed`, as in the paper; success = within 0.5 m of the goal, "
        "no collision; speed is the mean over successful runs (m/s).",
        "",
        markdown(summaries, scenarios, methods),
        "",
        "Totals over every scenario and mode:",
        "",
        "| method | runs | success | collisions | pedestrian | negative | other |",
        "|---|---|---|---|---|---|---|",
        *[
            f"| {LABELS.get(m, m)} | {t['runs']} | {t['success']} | {t['collisions']} | {t['pedestrian']} "
            f"| {t['negative']} | {t['other']} |"
            for m, t in total.items()
        ],
        "",
        "The paper's table (a real SCOUT, VLP-16 at 0.8 m, TEB planner, 12 runs per method and mode; "
        "Autoware's perception is PointPillars with an HD map):",
        "",
        paper_markdown(scenarios),
        "",
    ]
    for path in figure_paths:
        lines.append(f"![{path.stem}]({os.path.relpath(path, docs)})")
    if animation is not None:
        lines += ["", f"One run, animated (the planner's costmap in red): ![{animation.stem}]"
                      f"({os.path.relpath(animation, docs)})"]  # fmt: skip
    lines += ["", end]
    return "\n".join(lines)


def _timing(ran: int, minutes: float) -> str:
    return f"this invocation ran {ran} of them in {minutes:.0f} minutes on this machine" + (
        "" if ran else ", the rest were read back from earlier invocations"
    )


def write_section(results: Path, text: str) -> Path:
    document = results.read_text() if results.exists() else "# Results\n"
    results.write_text(replace_section(document, SECTION, text, at_end=True))
    return results
