#!/usr/bin/env python3
"""The auto-label adaptation study (docs/training.md): the shipped model fine-tuned on a robot it
never saw with no hand labels, against the alternatives. Rows:

- the shipped model;
- fine-tuned on the pool's auto-labels (cad-train autolabel; config/adapt_auto.yaml);
- the auto-labels and the same frames unlabelled for a mean teacher (config/adapt_auto_teacher.yaml);
- the mean teacher on the same frames, unlabelled (config/adapt.yaml, no labels at all);
- 5% of the pool labelled exactly, the rest unlabelled (config/adapt.yaml: the hand-label recipe);
- every pool frame labelled exactly (config/adapt.yaml);
- every pool frame labelled exactly, with each auto-label row's own recipe: the ceiling each auto row
  is measured against (only the labels differ).

Each is scored on the test split; the auto-labels themselves are scored against the exact truth.
Runs are kept in OUT/<row>/, so a second call continues.

    cad-sim benchmark --config config/adapt_auto_street_qt64.yaml --out data/adapt_auto_street_qt64
    build/venv/bin/python tools/auto_adaptation.py --data data/adapt_auto_street_qt64 --out runs/auto_study
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import time
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from cad_layer.model import SHIPPED_MODEL  # noqa: E402
from cad_train.data.kitti import Sequence, sequence_vehicle  # noqa: E402
from cad_train.data.selection import select  # noqa: E402
from cad_train.label.autolabel import AutolabelSettings, autolabel  # noqa: E402
from cad_train.label.autolabel_score import score_against_truth  # noqa: E402
from cad_train.sim.benchmark_set import load_benchmark_set  # noqa: E402
from cad_train.training.config import CADConfig  # noqa: E402
from cad_train.training.fit import fit  # noqa: E402
from tools.semi_adaptation import run as exact_run  # noqa: E402
from tools.semi_adaptation import scored_run, scores  # noqa: E402


def auto_dataset(data: Path, out: Path) -> tuple[Path, dict]:
    """OUT/auto_data: the pool auto-labelled, val and test the exact sequences (linked); and the
    labeller's scores against the exact truth, pooled over the pool's recordings."""
    root, report = out / "auto_data", out / "auto_labels.json"
    if report.exists():
        return root, json.loads(report.read_text())
    spec = load_benchmark_set(data / "benchmark.yaml")
    (root / "sequences").mkdir(parents=True, exist_ok=True)
    shutil.copy(data / "benchmark.yaml", root / "benchmark.yaml")
    sums, seconds = {"observable": 0.0, "trusted": 0.0, "abstain": 0.0}, 0.0
    pool = [e.sequence for e in spec.sequences if e.split == "train"]
    for entry in spec.sequences:
        source, target = data / "sequences" / entry.sequence, root / "sequences" / entry.sequence
        if entry.split != "train":
            if not target.exists():
                target.symlink_to(source.resolve(), target_is_directory=True)
            continue
        recording = Sequence(source)
        start = time.perf_counter()
        settings = AutolabelSettings(ego_box=robot_body(recording))
        labelled = Sequence(autolabel(recording, target, sequence_vehicle(recording), settings, True))
        seconds += time.perf_counter() - start
        score = score_against_truth(recording, labelled)
        print(f"{entry.sequence}: {json.dumps({k: round(score[k], 4) for k in sums})}", flush=True)
        for k in sums:
            sums[k] += score[k] / len(pool)
    summary = sums | {"recordings": len(pool), "seconds": round(seconds, 1)}
    report.write_text(json.dumps(summary, indent=1))
    return root, summary


def robot_body(recording: Sequence) -> tuple[float, float, float, float] | None:
    """The --ego-box a user gives for this robot: cad-sim's drawn body (front, back, left, right
    around the LiDAR), 5 cm wider."""
    body = recording.meta.get("config", {}).get("effects", {}).get("ego_body")
    return None if not body else tuple(round(v + 0.05, 3) for v in body[:4])


def auto_run(auto_root: Path, out: Path, cfg: CADConfig, init: Path, data: Path, teacher: bool = False) -> dict:
    """A fine-tune on the pool's auto-labels (OUT/auto); with `teacher`, the same frames also train
    unlabelled, for a mean teacher (OUT/auto_teacher, config/adapt_auto_teacher.yaml: a user passes
    the folder as --data and --unlabeled)."""
    title = "auto-labels + mean teacher" if teacher else "auto-labels"
    return recipe_run(auto_root, out / ("auto_teacher" if teacher else "auto"), cfg, init, data, teacher, title)


def recipe_run(labels: Path, folder: Path, cfg: CADConfig, init: Path, data: Path, teacher: bool, title: str) -> dict:
    """A fine-tune with `cfg` on the pool labelled as in `labels` (the auto-labels, or the exact truth:
    the same recipe with only the labels changed); with `teacher` the same frames also train
    unlabelled. Kept in `folder`; scored on `data`'s test split."""
    done = folder / "test.json"
    if done.exists():
        return json.loads(done.read_text())
    train, val = select([labels], [], 1.0, None, cfg.train.frame_stride, cfg.train.seed, True)
    if teacher:
        train += [replace(ref, labeled=False) for ref in train]
    fit(cfg, train, val, folder, init=init)
    return scored_run(folder, train, data, 1.0, title, init)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--data", type=Path, required=True)
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--init", type=Path, default=SHIPPED_MODEL)
    parser.add_argument("--rows", default=",".join(ROWS))
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    hand, auto = CADConfig.load(Path("config/adapt.yaml")), CADConfig.load(Path("config/adapt_auto.yaml"))
    both = CADConfig.load(Path("config/adapt_auto_teacher.yaml"))
    shipped = args.out / "shipped.json"
    if not shipped.exists():
        shipped.write_text(json.dumps(scores(args.init, args.data), indent=1))
    rows = {"shipped": {"mode": "the shipped model", **json.loads(shipped.read_text())}}
    labels = None
    for name in args.rows.split(","):
        if name == "auto":
            auto_root, labels = auto_dataset(args.data, args.out)
            rows[name] = auto_run(auto_root, args.out, auto, args.init, args.data)
        elif name == "auto_teacher":
            auto_root, labels = auto_dataset(args.data, args.out)
            rows[name] = auto_run(auto_root, args.out, both, args.init, args.data, teacher=True)
        elif name == "teacher":  # no labels: every pool frame unlabelled
            rows[name] = exact_run(args.data, args.out, 0.0, "teacher", hand, args.init)
        elif name == "hand5":
            rows[name] = exact_run(args.data, args.out, 0.05, "teacher", hand, args.init)
        elif name == "all":
            rows[name] = exact_run(args.data, args.out, 1.0, "labels", hand, args.init)
        elif name == "exact_auto":  # adapt_auto.yaml's recipe on the exact labels: the auto row's ceiling
            rows[name] = recipe_run(args.data, args.out / name, auto, args.init, args.data, False, "exact labels")
        elif name == "exact_teacher":  # adapt_auto_teacher.yaml's on the exact labels: auto_teacher's ceiling
            title = "exact labels + mean teacher"
            rows[name] = recipe_run(args.data, args.out / name, both, args.init, args.data, True, title)
        else:
            raise SystemExit(f"unknown row {name!r}: {', '.join(ROWS)}")
        print(name, json.dumps(rows[name]), flush=True)
    print(table(rows, labels))
    (args.out / "table.md").write_text(table(rows, labels) + "\n")


TITLES = {
    "shipped": "the shipped model",
    "auto": "auto-labels only (adapt_auto.yaml)",
    "auto_teacher": "auto-labels + mean teacher on the same frames (adapt_auto_teacher.yaml)",
    "teacher": "mean teacher, the same frames unlabelled",
    "hand5": "5% exact labels + the rest unlabelled",
    "all": "every frame labelled exactly (adapt.yaml: half the draws, no teacher)",
    "exact_auto": "every frame labelled exactly, adapt_auto.yaml's recipe (auto's ceiling)",
    "exact_teacher": "every frame labelled exactly + mean teacher, adapt_auto_teacher.yaml's recipe "
    "(auto_teacher's ceiling)",
}
ROWS = tuple(name for name in TITLES if name != "shipped")  # what --rows can ask for; shipped is always scored
# Each auto-label row against the same recipe on the exact labels: only the labels differ. The
# study's first ceiling ("all", config/adapt.yaml) drew half as many samples and had no teacher, and
# 8 exact frames with the teacher read 9 points above it on the dock (stop 44).
CEILINGS = {"auto": "exact_auto", "auto_teacher": "exact_teacher"}


def table(rows: dict, labels: dict | None) -> str:
    head = "| training | labelled / unlabelled samples | test accuracy | test MAE (m) | gap closed (accuracy / MAE) |"
    lines = [head, "|---" * 5 + "|"]
    base = rows["shipped"]
    for name, r in rows.items():
        counts = f"{r['labelled']} / {r['unlabelled']}" if "labelled" in r else "-"
        ceiling = CEILINGS.get(name) if CEILINGS.get(name) in rows else "all"
        top = rows.get(ceiling)
        closed = "-"
        if top and name not in ("shipped", *CEILINGS.values(), "all"):
            gaps = [(r[k] - base[k]) / (top[k] - base[k]) if top[k] != base[k] else float("nan")
                    for k in ("total_accuracy", "total_mae")]  # fmt: skip
            closed = f"{100 * gaps[0]:.0f}% / {100 * gaps[1]:.0f}% (of {ceiling})"
        accuracy = f"{100 * r['total_accuracy']:.2f}%"
        lines.append(f"| {TITLES[name]} | {counts} | {accuracy} | {r['total_mae']:.3f} | {closed} |")
    if labels:
        lines.append("")
        lines.append(
            f"The auto-labels of the {labels['recordings']} pool recordings against the exact truth: "
            f"{100 * labels['observable']:.1f}% within 0.5 m on observable directions, {100 * labels['trusted']:.1f}% "
            f"where the labeller is sure, {100 * labels['abstain']:.1f}% abstained ({labels['seconds']:.0f} s)."
        )
    return "\n".join(lines)


if __name__ == "__main__":
    main()
