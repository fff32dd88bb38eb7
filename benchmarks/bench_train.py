"""Training throughput: optimiser steps of CADNet on real cad-sim samples, per preset and fusion.

    python -m benchmarks.bench_train [--steps 10]

Samples are VLP-16 street frames with 4 history frames (5 x ~25k points), pillarized by the
native pillarizer. Reported: the median time of one step (forward, CADLoss, backward, AdamW) and
samples/s; the data side (reading and pillarizing one sample); and SAM's cost against single-frame
fusion on the same batches (same process). torch uses the threads it is given (2 on this machine).
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import torch

from cad_train.config import CADConfig
from cad_train.data.samples import CADDataset, Collate
from cad_train.data.selection import select
from cad_train.losses import semi_supervised_loss
from cad_train.model import CADNet
from cad_train.sim.generate import SequenceConfig, generate_sequence


def step_ms(cfg: CADConfig, batches: list[dict], steps: int) -> float:
    torch.manual_seed(0)
    net = CADNet(cfg.grid, cfg.model)
    opt = torch.optim.AdamW(net.parameters(), lr=1e-3)
    times = []
    for k in range(steps + 1):
        batch = batches[k % len(batches)]
        start = time.perf_counter()
        out = net(batch["features"], batch["pillar_index"], batch["batch_size"])
        loss = semi_supervised_loss(out, batch["labels"], batch["labeled"], 10.0, cfg.loss, cfg.model.head)
        opt.zero_grad()
        loss.backward()
        opt.step()
        if k:  # the first step warms up
            times.append(time.perf_counter() - start)
    return 1000 * statistics.median(times)


def batches_for(cfg: CADConfig, root: Path, count: int) -> tuple[list[dict], float]:
    refs, _ = select([root], [])
    data = CADDataset(refs, cfg.grid.spec(), cfg.model.num_history)
    collate = Collate(data.grid, data.num_history)
    start = time.perf_counter()
    samples = [data[i % len(data)] for i in range(count * cfg.train.batch_size)]
    per_sample = 1000 * (time.perf_counter() - start) / len(samples)
    bs = cfg.train.batch_size
    return [collate(samples[i * bs : (i + 1) * bs]) for i in range(count)], per_sample


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=10)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        generate_sequence(SequenceConfig(scenario="street", frames=12, seed=5), tmp)
        print(f"torch {torch.__version__}, {torch.get_num_threads()} threads")
        print("| preset | fusion | batch | data ms/sample | step ms (median) | samples/s |")
        print("|---|---|---|---|---|---|")
        results = {}
        for preset, batch in (("cpu", 4), ("paper", 2)):
            base = CADConfig.load(f"config/{preset}.yaml")
            for fusion in ("sam", "single"):
                cfg = CADConfig(
                    **{
                        **base.model_dump(),
                        "model": {**base.model.model_dump(), "fusion": fusion},
                        "train": {**base.train.model_dump(), "batch_size": batch},
                    }
                )
                batches, data_ms = batches_for(cfg, Path(tmp), 3)
                ms = step_ms(cfg, batches, args.steps)
                results[(preset, fusion)] = ms
                print(f"| {preset} | {fusion} | {batch} | {data_ms:.1f} | {ms:.0f} | {1000 * batch / ms:.1f} |")
        for preset in ("cpu", "paper"):
            ratio = results[(preset, "sam")] / results[(preset, "single")]
            print(f"\n{preset}: a SAM step costs {ratio:.2f}x a single-frame step")


if __name__ == "__main__":
    main()
