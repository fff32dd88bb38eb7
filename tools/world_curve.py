"""The learning curve against distinct worlds (issue 28): the long-lived run's settings, trained to the
same number of samples on 40, 200, 1,000, ... distinct worlds (the training stream cycling through
them), each candidate scored on benchmark v2's test split. Runs resume: stop it and call it again.

    build/venv/bin/python tools/world_curve.py --worlds 40,200,1000,5000 --samples 60000 \
        [--v2 data/scorecard/v2_test] [--out out/world_curve] [--threads 1] [--into docs/training.md]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import yaml

from cad_train.common.doc_sections import markers, replace_section
from cad_train.evaluation.runner import evaluate
from cad_train.evaluation.session import dataset_selection
from cad_train.methods.registry import CADMethod
from cad_train.reports.scorecard import CONFIGS, test_split
from cad_train.training.devices import resolve_device
from cad_train.training.export import export
from cad_train.training.long_run.run import LongRun, SessionLimits, open_run, train

SECTION = "world-curve"


def curve_point(worlds: int, samples: int, out: Path, v2: Path, threads: int) -> dict:
    """Trains (or resumes) the run on `worlds` distinct worlds to `samples` samples; its candidate's scores."""
    # The shipped run's settings from scratch: a warm start would bring the worlds its source saw.
    settings = yaml.safe_load((CONFIGS / "runs" / "cpu_rt_half.yaml").read_text()) | {
        "distinct_worlds": worlds,
        "warm_start": None,
    }
    config = out / f"worlds_{worlds}.yaml"
    out.mkdir(parents=True, exist_ok=True)
    config.write_text(yaml.safe_dump(settings, sort_keys=False))
    name = f"worlds_{worlds}"
    train(name, config, SessionLimits(hours=1e6, threads=threads, max_samples=samples), out)
    folder, stored, _ = open_run(name, None, out)
    run = LongRun(folder, stored, resolve_device("cpu"))
    run.load()
    model = export(run.candidate(folder / "candidate.pt"), folder / "candidate_model.pt")
    scores = evaluate(CADMethod(model), dataset_selection(v2, "test", None, 1)).scores
    return {"worlds": worlds, "samples": run.counters["samples"], "hours": run.counters["seconds"] / 3600,
            "total": scores["total_accuracy"], "observable": scores["observable_accuracy"]}  # fmt: skip


def table(points: list[dict]) -> str:
    begin, end = markers(SECTION)
    lines = [begin, "", "| distinct worlds | samples seen | hours | v2 test: all | v2 test: observable |",
             "|---|---|---|---|---|"]  # fmt: skip
    for p in points:
        lines.append(f"| {p['worlds']:,} | {p['samples']:,} | {p['hours']:.2f} | {100 * p['total']:.2f}% "
                     f"| {100 * p['observable']:.2f}% |")  # fmt: skip
    return "\n".join([*lines, "", end])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--worlds", default="40,200,1000,5000", help="comma-separated counts of distinct worlds")
    parser.add_argument("--samples", type=int, default=60_000, help="samples each run trains on")
    parser.add_argument("--v2", type=Path, default=Path("data/scorecard/v2_test"))
    parser.add_argument("--out", type=Path, default=Path("out/world_curve"))
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--into", type=Path, help="write the table into this document's marked section")
    args = parser.parse_args()
    v2 = test_split(CONFIGS / "benchmark_v2.yaml", args.v2)
    points = [curve_point(int(n), args.samples, args.out, v2, args.threads) for n in args.worlds.split(",")]
    text = table(points)
    print(text)
    if args.into:
        args.into.write_text(replace_section(args.into.read_text(), SECTION, text, at_end=True))


if __name__ == "__main__":
    main()
