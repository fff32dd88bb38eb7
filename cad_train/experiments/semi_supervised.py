"""Does unlabelled data help? Labelled-only against labelled + unlabelled, same labelled frames.

    python -m cad_train.experiments.semi_supervised --data data/benchmark --out runs/semi

On the cad-sim benchmark set: a share of the labelled group-A training frames keeps its labels
(--labeled-fraction), run 1 trains on those alone, run 2 adds the unlabelled sequences of group A
(run 3, with --other-group, those of group B). Each is evaluated on the test sequences of group A:
MAE, accuracy, MAE over correct directions and mean confidence. Prints a markdown table.
"""

from __future__ import annotations

import argparse
import json
import logging
from pathlib import Path

import torch

from cad_train.config import CADConfig
from cad_train.data.samples import CADDataset
from cad_train.data.selection import benchmark_refs, keep_labels
from cad_train.export import load_checkpoint
from cad_train.train import evaluate, fit, make_loader


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--data", type=Path, required=True)
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--config", type=Path, default=Path("config/cpu.yaml"))
    parser.add_argument("--labeled-fraction", type=float, default=0.2)
    parser.add_argument("--epochs", type=int, default=8)
    parser.add_argument("--other-group", action="store_true", help="also run with group B's unlabelled data")
    parser.add_argument("--unlabeled-weight", type=float, help="lambda, instead of the config's")
    parser.add_argument("--skip-labelled-only", action="store_true", help="only the runs with unlabelled data")
    args = parser.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    base = CADConfig.load(args.config)
    loss = base.loss.model_dump() | (
        {"unlabeled_weight": args.unlabeled_weight} if args.unlabeled_weight is not None else {}
    )
    cfg = CADConfig(**{**base.model_dump(), "loss": loss, "train": {**base.train.model_dump(), "epochs": args.epochs}})
    stride = cfg.train.frame_stride
    labeled = keep_labels(
        benchmark_refs(args.data, stride, split="train", group="A", labeled=True),
        args.labeled_fraction,
        None,
        cfg.train.seed,
    )
    val = benchmark_refs(args.data, stride, split="val", group="A")
    test = benchmark_refs(args.data, stride, split="test", group="A")
    runs = {} if args.skip_labelled_only else {"labelled only": []}
    runs["+ unlabelled, same group (A)"] = benchmark_refs(args.data, stride, split="train", group="A", labeled=False)
    if args.other_group:
        runs["+ unlabelled, other group (B)"] = benchmark_refs(
            args.data, stride, split="train", group="B", labeled=False
        )
    rows = []
    for name, unlabeled in runs.items():
        name = f"{name}, lambda {cfg.loss.unlabeled_weight:g}" if unlabeled else name
        out = args.out / name.replace(" ", "_").replace(",", "").replace("(", "").replace(")", "").replace(
            "+", "plus"
        ).replace(" ", "_")
        best = fit(cfg, labeled + unlabeled, val, out, data_summary={"experiment": name})
        net, _, _ = load_checkpoint(best)
        loader = make_loader(CADDataset(test, cfg.grid.spec(), cfg.model.num_history), cfg, shuffle=False)
        scores = evaluate(net, loader, cfg.grid.spec(), torch.device("cpu"))
        rows.append({"run": name, "labelled": len(labeled), "unlabelled": len(unlabeled), **scores})
    (args.out / "results.json").write_text(json.dumps(rows, indent=1))
    print("| run | labelled samples | unlabelled samples | MAE (m) | accuracy | MAE correct (m) | confidence |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r['run']} | {r['labelled']} | {r['unlabelled']} | {r['total_mae']:.3f} | "
            f"{100 * r['total_accuracy']:.1f}% | {r['total_mae_correct']:.3f} | {r['confidence']:.3f} |"
        )


if __name__ == "__main__":
    main()
