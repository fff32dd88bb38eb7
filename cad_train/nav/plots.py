"""Top views of navigation runs: the world's static geometry, the route, each method's trajectories
with their outcomes and where they collided; and an animation of one run with its costmap."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.animation import FuncAnimation, PillowWriter  # noqa: E402
from matplotlib.colors import ListedColormap  # noqa: E402
from matplotlib.patches import Polygon  # noqa: E402

from cad_train.nav.robot import RobotSpec  # noqa: E402
from cad_train.nav.terrain import Terrain  # noqa: E402

# free, object, step, void
TERRAIN_COLOURS = ListedColormap(["#f4f4f0", "#555555", "#e08a2c", "#2c5fa8"])
OUTCOME_COLOURS = {
    "success": "#2a9d3a",
    "collision": "#d62728",
    "stuck": "#9467bd",
    "timeout": "#8c564b",
    "crashed": "#000000",
}
CONTACT_MARKERS = {"pedestrian": "P", "negative": "v", "other": "X"}


def draw_terrain(ax, terrain: Terrain, route: np.ndarray, view: np.ndarray | None = None) -> None:
    ax.imshow(
        terrain.kind,
        origin="lower",
        extent=terrain.extent,
        cmap=TERRAIN_COLOURS,
        vmin=0,
        vmax=3,
        interpolation="nearest",
    )
    ax.plot(route[:, 0], route[:, 1], "--", color="#1f77b4", lw=1, label="route")
    ax.plot(*route[0], "o", color="#1f77b4", ms=5)
    ax.plot(*route[-1], "*", color="#1f77b4", ms=11)
    pts = route if view is None else view
    lo, hi = pts.min(axis=0) - 4.0, pts.max(axis=0) + 4.0
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")


def draw_runs(ax, results) -> None:
    for r in results:
        colour = OUTCOME_COLOURS[r.outcome]
        ax.plot(r.trajectory[:, 1], r.trajectory[:, 2], color=colour, lw=1.1, alpha=0.85)
        if r.contact is not None:
            ax.plot(r.contact.x, r.contact.y, CONTACT_MARKERS[r.contact.kind], color=colour, ms=8, mec="k", mew=0.6)


def scenario_figure(
    scenario_name: str, mode: str, terrain: Terrain, route: np.ndarray, runs_by_method: dict, labels: dict, out: Path
) -> Path:
    """One panel per method: its runs of this scenario and mode over the first run's world."""
    methods = list(runs_by_method)
    fig, axes = plt.subplots(len(methods), 1, figsize=(9, 2.6 * len(methods) + 0.6), squeeze=False)
    view = np.concatenate([route] + [r.trajectory[:, 1:3] for rs in runs_by_method.values() for r in rs])
    for ax, method in zip(axes[:, 0], methods, strict=True):
        draw_terrain(ax, terrain, route, view)
        runs = runs_by_method[method]
        draw_runs(ax, runs)
        ok = sum(r.outcome == "success" for r in runs)
        ax.set_title(f"{labels.get(method, method)}: {ok}/{len(runs)} reached the goal", fontsize=9)
        ax.tick_params(labelsize=7)
    handles = [plt.Line2D([], [], color=c, label=o) for o, c in OUTCOME_COLOURS.items()]
    handles += [plt.Line2D([], [], ls="", marker=m, color="k", label=f"hit: {k}") for k, m in CONTACT_MARKERS.items()]
    fig.legend(handles=handles, loc="lower center", ncol=4, fontsize=7, frameon=False)
    fig.suptitle(
        f"{scenario_name}, {mode}: trajectories over the first run's world "
        "(grey: objects, orange: steps and drops, blue: voids)",
        fontsize=9,
    )
    fig.tight_layout(rect=(0, 0.05, 1, 0.97))
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def animate(
    result, terrain: Terrain, route: np.ndarray, out: Path, spec: RobotSpec | None = None, every: int = 2
) -> Path:
    """A GIF of a recorded run (run(..., record=True)): the world, the planner's costmap window in
    red, the pedestrians, the footprint and the local goal."""
    spec = spec or RobotSpec()
    frames = result.frames[::every]
    if not frames:
        raise ValueError("the run was not recorded: run it with record=True")
    fig, ax = plt.subplots(figsize=(5.6, 3.5), dpi=80)
    draw_terrain(ax, terrain, route)
    cost = ax.imshow(
        np.zeros((2, 2)),
        origin="lower",
        cmap=ListedColormap([(0, 0, 0, 0), (0.85, 0.1, 0.1, 0.55)]),
        vmin=0,
        vmax=1,
        interpolation="nearest",
    )
    body = Polygon(np.zeros((4, 2)), closed=True, fc="#1f77b4", ec="k")
    ax.add_patch(body)
    (people,) = ax.plot([], [], "o", color="#ff7f0e", ms=6, mec="k")
    (target,) = ax.plot([], [], "+", color="k", ms=9)
    (trail,) = ax.plot([], [], color=OUTCOME_COLOURS[result.outcome], lw=1.2)
    title = ax.set_title("", fontsize=9)
    times = result.trajectory[:, 0]

    def show(frame):
        cost.set_data(frame.lethal.astype(float))
        cost.set_extent(frame.window)
        body.set_xy(spec.footprint(*frame.pose))
        people.set_data(frame.pedestrians[:, 0], frame.pedestrians[:, 1])
        target.set_data([frame.local_goal[0]], [frame.local_goal[1]])
        upto = times <= frame.t
        trail.set_data(result.trajectory[upto, 1], result.trajectory[upto, 2])
        x, y, _ = frame.pose
        ax.set_xlim(x - 9, x + 9)
        ax.set_ylim(y - 5.5, y + 5.5)
        title.set_text(f"{result.scenario} {result.mode}, {result.method}: t = {frame.t:4.1f} s ({result.outcome})")
        return cost, body, people, target, trail, title

    anim = FuncAnimation(fig, show, frames=frames, blit=False)
    out.parent.mkdir(parents=True, exist_ok=True)
    anim.save(out, writer=PillowWriter(fps=max(1, 10 // every)))
    plt.close(fig)
    return out
