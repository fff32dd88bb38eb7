#!/usr/bin/env python3
"""Benchmark v2's two test trails as v2 draws them (cad-sim's grass floating over the ditches) and
drawn again from the same configs with grass standing on its ground (SensorEffects.grass_on_its_ground,
stop 44), and each model on both (docs/training.md, stop 45). Since stop 46 the
scorecard scores all of v2's test split with this fix on (scorecard.V2_ERRATA).

    build/venv/bin/python tools/v2_trail_grass_check.py models/cad_cpu_sim.pt cand.pt [--out data/v2_trails]
"""

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from cad_train.evaluation.runner import evaluate  # noqa: E402
from cad_train.evaluation.session import dataset_selection  # noqa: E402
from cad_train.methods.registry import CADMethod  # noqa: E402
from cad_train.sim.benchmark_set import generate_benchmark_set, load_benchmark_set  # noqa: E402

TRAILS = ["test_trail_os164", "test_trail_paved_vlp16"]


def trails(grass_on_its_ground: bool):
    spec = load_benchmark_set(Path("config/benchmark_v2.yaml")).subset(split="test", only=TRAILS)
    return spec.with_effects(grass_on_its_ground=True) if grass_on_its_ground else spec


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("models", nargs="+", type=Path)
    parser.add_argument("--out", type=Path, default=Path("data/v2_trails"))
    args = parser.parse_args()
    folders = {}
    for name, grass in (("as v2 draws them", False), ("grass on its ground", True)):
        folders[name] = args.out / ("grass_on_its_ground" if grass else "as_v2")
        generate_benchmark_set(trails(grass), folders[name])  # kept while the configs match
    print("| model | trails as v2 draws them (observable) | with grass on its ground (observable) |")
    print("|---|---|---|")
    for model in args.models:
        method = CADMethod(model)
        cells = [100 * evaluate(method, dataset_selection(f, "test", None, 1)).scores["observable_accuracy"]
                 for f in folders.values()]  # fmt: skip
        print(f"| {model.name} | {cells[0]:.1f}% | {cells[1]:.1f}% |", flush=True)


if __name__ == "__main__":
    main()
