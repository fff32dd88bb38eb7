#!/usr/bin/env python3
"""The semi-supervised adaptation study (docs/training.md): the shipped model fine-tuned on a robot
it never saw, with 1%, 5% or 20% of the pool's frames labelled, from the labels alone or with the
rest of the pool unlabelled (the paper's entropy terms, or the mean teacher); scored on the test
split. Each run's scores are kept in OUT/<run>/test.json, so a second call continues.

    cad-sim benchmark --config config/adapt_trail_qt64.yaml --out data/adapt_trail_qt64
    build/venv/bin/python tools/semi_adaptation.py --data data/adapt_trail_qt64 --out runs/adapt_study \
        --results docs/results.md
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from cad_layer.model import SHIPPED_MODEL, CADModel  # noqa: E402
from cad_train.common.doc_sections import markers, replace_section  # noqa: E402
from cad_train.data.selection import select  # noqa: E402
from cad_train.evaluation.runner import evaluate  # noqa: E402
from cad_train.evaluation.session import dataset_selection  # noqa: E402
from cad_train.methods.registry import CADMethod  # noqa: E402
from cad_train.training.config import CADConfig  # noqa: E402
from cad_train.training.export import export  # noqa: E402
from cad_train.training.fit import fit  # noqa: E402

MODES = {"labels": None, "entropy": "entropy", "teacher": "teacher"}  # mode -> unlabeled_mode


def scores(model: Path, data: Path) -> dict:
    result = evaluate(CADMethod(model), dataset_selection(data, "test", None, 1))
    keep = ("frames", "total_accuracy", "total_mae", "confidence")
    return {k: result.scores[k] for k in keep if k in result.scores}


def run(data: Path, out: Path, fraction: float, mode: str, cfg: CADConfig, init: Path) -> dict:
    folder = out / f"{mode}_{round(fraction * 100)}pct"
    done = folder / "test.json"
    if done.exists():
        return json.loads(done.read_text())
    kind, *options = mode.split("@")  # teacher@0.7@1: threshold 0.7, start after epoch 1
    loss = cfg.loss if MODES[kind] is None else cfg.loss.model_copy(update={"unlabeled_mode": MODES[kind]})
    if options:
        loss = loss.model_copy(update={"teacher_threshold": float(options[0])})
    if len(options) > 1:
        loss = loss.model_copy(update={"teacher_start": int(options[1])})
    train_cfg = cfg.train
    if kind == "labels" and train_cfg.labeled_share and train_cfg.samples_per_epoch:
        # as many labelled draws per epoch as the runs with unlabelled data, without their unlabelled
        # draws (the paper's P_l against P_l + P_u: the same labels, more data)
        samples = round(train_cfg.samples_per_epoch * train_cfg.labeled_share)
        train_cfg = train_cfg.model_copy(update={"samples_per_epoch": samples})
    cfg = CADConfig(**{**cfg.model_dump(), "loss": loss.model_dump(), "train": train_cfg.model_dump()})
    train, val = select([data], [], fraction, None, cfg.train.frame_stride, cfg.train.seed, True, kind != "labels")
    fit(cfg, train, val, folder, init=init)
    return scored_run(folder, train, data, fraction, mode, init)


def decode_quantile_of(model: Path) -> float | None:
    """How an exported model decodes its rays (None: argmax): a fine-tune of it is exported the
    same way, so a row differs from the model it started from by its weights alone."""
    return CADModel.load(model, backend="torchscript").meta.decode_quantile


def scored_run(folder: Path, train: list, data: Path, fraction: float, mode: str, init: Path) -> dict:
    """A finished fine-tune's row: its last epoch exported (decoded as `init` is) and scored on the
    test split (kept in folder/test.json). The last epoch, not the best on val: one val sequence
    chose epoch 0 for every mode (noise)."""
    model = export(folder / "checkpoints" / "last.pt", folder / "model.pt", decode_quantile_of(init))
    row = {
        "fraction": fraction,
        "mode": mode,
        "labelled": sum(r.labeled for r in train),
        "unlabelled": sum(not r.labeled for r in train),
        **scores(model, data),
    }
    (folder / "test.json").write_text(json.dumps(row, indent=1))
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--data", type=Path, required=True)
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--config", type=Path, default=Path("config/adapt.yaml"))
    parser.add_argument("--init", type=Path, default=SHIPPED_MODEL)
    parser.add_argument("--fractions", default="0.01,0.05,0.2")
    parser.add_argument("--modes", default="labels,teacher,entropy")
    parser.add_argument("--results", type=Path, help="write the table into this file's adaptation section")
    args = parser.parse_args()
    cfg = CADConfig.load(args.config)
    args.out.mkdir(parents=True, exist_ok=True)
    shipped = args.out / "shipped.json"
    if not shipped.exists():
        shipped.write_text(json.dumps(scores(args.init, args.data), indent=1))
    rows = [{"fraction": 0.0, "mode": "none (the shipped model)", **json.loads(shipped.read_text())}]
    for fraction in (float(f) for f in args.fractions.split(",")):
        for mode in args.modes.split(","):
            rows.append(run(args.data, args.out, fraction, mode, cfg, args.init))
            print(json.dumps(rows[-1]), flush=True)
    lines = [
        "| labelled share | training | labelled / unlabelled samples | test accuracy | test MAE (m) | confidence |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        counts = f"{r['labelled']} / {r['unlabelled']}" if "labelled" in r else "-"
        lines.append(
            f"| {100 * r['fraction']:.0f}% | {r['mode']} | {counts} | {100 * r['total_accuracy']:.2f}% "
            f"| {r['total_mae']:.3f} | {r.get('confidence', float('nan')):.3f} |"
        )
    table = "\n".join(lines)
    (args.out / "table.md").write_text(table + "\n")
    print(table)
    if args.results:
        args.results.write_text(replace_section(args.results.read_text(), "adaptation", section(args, table), True))


def section(args, table: str) -> str:
    begin, end = markers("adaptation")
    command = (
        f"build/venv/bin/python tools/semi_adaptation.py --data {args.data} --out {args.out} "
        f"--fractions {args.fractions} --modes {args.modes} --results {args.results}"
    )
    return "\n".join(
        [
            begin,
            "## Adapting the shipped model to an unseen robot: labels alone, or with unlabelled frames",
            "",
            "```",
            f"cad-sim benchmark --config config/adapt_trail_qt64.yaml --out {args.data}",
            command,
            "```",
            "",
            "A Hesai QT64 dome (in no training set) on a robot 0.3-1.2 m up, on trails (a scene kind the shipped "
            "model was never trained on): a pool of 300 samples, of which 1%, 5% or 20% keep their labels; the "
            "shipped model fine-tuned (`config/adapt.yaml`, 4 epochs) on those labels alone, or with the rest of "
            "the pool unlabelled (`teacher@0.7@1`: the mean teacher's borders where it is at least 0.7 sure, from "
            "epoch 1, config/adapt.yaml's and the default; `entropy`: the paper's entropy and variance terms). "
            "Every run draws the same 320 labelled samples per epoch; the last epoch is scored on the 75 test "
            "frames (3 sequences). "
            "Why each choice, and what failed: docs/training.md.",
            "",
            table,
            end,
        ]
    )


if __name__ == "__main__":
    main()
