"""The planner's costmap window at a few moments of cad-nav runs, one row per run: what a stuck or
colliding run saw (docs/navigation.md). Each panel shows the lethal cells, the robot (blue, with its
heading) and the local goal it was steering for (green star).

    build/venv/bin/python tools/nav_costmap_frames.py --run stairhall:static:6 --run stairhall:static:8 \\
        --at 10 --at 30 --out docs/figures/nav/stairhall_stuck.png
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from cad_train.nav.loop import run  # noqa: E402
from cad_train.nav.perception import make_perception  # noqa: E402
from cad_train.nav.scenarios import build_scenario  # noqa: E402

LATENCY_S = 0.08  # s of compute honoured per costmap: about the shipped model's on 2 cores


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--run", action="append", required=True, help="SCENARIO:MODE:SEED, repeatable")
    parser.add_argument("--method", default="cad")
    parser.add_argument("--model", type=Path, default=None, help="exported model; default: the shipped one")
    parser.add_argument("--at", type=float, action="append", help="s into the run, repeatable; default: its end")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args(argv)
    runs = []
    for spec in args.run:
        try:
            scenario, mode, seed = spec.split(":")
            runs.append((scenario, mode, int(seed)))
        except ValueError:
            parser.error(f"--run takes SCENARIO:MODE:SEED, got {spec!r}")
    columns = len(args.at) if args.at else 1
    # one panel per run (its end) lies in a row of up to four; with --at, a row per run
    shape = (-(-len(runs) // 4), min(len(runs), 4)) if columns == 1 else (len(runs), columns)
    fig, grid = plt.subplots(*shape, figsize=(4.2 * shape[1], 4.2 * shape[0]), squeeze=False)
    axes = grid.reshape(len(runs) if columns > 1 else -1, columns)
    for ax in grid.ravel()[len(runs) * columns :]:
        ax.set_visible(False)
    for row, (scenario, mode, seed) in enumerate(runs):
        perception = make_perception(args.method, args.model)
        result = run(build_scenario(scenario, mode, seed), perception, record=True, latency_s=LATENCY_S)
        summary = result.summary()
        print(f"{scenario} {mode} {seed}: {summary['outcome']} after {summary['time_s']} s, {summary['distance_m']} m")
        if not result.frames:
            print("  no frames recorded", file=sys.stderr)
            continue
        times = args.at or [result.frames[-1].t]
        for column, t in enumerate(times):
            frame = min(result.frames, key=lambda f: abs(f.t - t))
            ax = axes[row, column]
            x0, x1, y0, y1 = frame.window
            ax.imshow(frame.lethal, origin="lower", extent=(x0, x1, y0, y1), cmap="Greys", vmin=0, vmax=1)
            x, y, yaw = frame.pose[:3]
            ax.plot(x, y, "bo")
            ax.arrow(x, y, np.cos(yaw), np.sin(yaw), color="b", width=0.03)
            ax.plot(*frame.local_goal[:2], "g*", ms=12)
            ax.set_title(f"{scenario} {mode} {seed}, t = {frame.t:.1f} s ({summary['outcome']})", fontsize=9)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(args.out, dpi=80)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
