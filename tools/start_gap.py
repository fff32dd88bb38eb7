"""How a candidate does at a start (its history the frame repeated), against the same worlds with
history (docs/training.md):

    python tools/start_gap.py CHECKPOINT [--run config/runs/cpu_rt_half.yaml] [--worlds 10]

CHECKPOINT is a cad-train checkpoint (`cad-train run NAME --candidate out.pt`). On the first
`--worlds` worlds of the run's validation stream it scores the first sample (frame 0: the history
is the frame repeated, as the runtime's first cloud) as it is and with the history slots zeroed,
and the next sample with its real history and with its history replaced by its current frame; on
all directions and on those whose border the sample's own frames show. It also prints the SAM's
mean weight with the real history and with the frame repeated.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch
import yaml

from cad_train.data.metrics import MetricAccumulator
from cad_train.sim.draw import VALIDATION_STREAM
from cad_train.training.export import load_checkpoint
from cad_train.training.long_run.run import RunSettings
from cad_train.training.long_run.stream import as_training_sample
from cad_train.training.loop import predict_depths


def zeroed(stats: torch.Tensor) -> torch.Tensor:
    out = stats.clone()
    out[:, 1:] = 0
    return out


def repeated(stats: torch.Tensor) -> torch.Tensor:
    out = stats.clone()
    out[:, 1:] = stats[:, :1]
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("checkpoint", type=Path)
    parser.add_argument("--run", type=Path, default=Path("config/runs/cpu_rt_half.yaml"))
    parser.add_argument("--worlds", type=int, default=10)
    args = parser.parse_args()
    torch.set_num_threads(1)
    net, cfg, _ = load_checkpoint(args.checkpoint)
    spec = RunSettings(**yaml.safe_load(args.run.read_text())).spec()
    firsts, nexts = [], []
    for index in range(args.worlds):
        samples = spec.world_samples(index, VALIDATION_STREAM)
        firsts.append(samples[0])
        nexts.append(samples[min(1, len(samples) - 1)])

    def score(samples, change=None) -> tuple[float, float, float]:
        scores = MetricAccumulator()
        for sample in samples:
            item = as_training_sample(sample, cfg.grid)
            stats = item["stats"][None] if change is None else change(item["stats"][None])
            depth, _ = predict_depths(net, {"stats": stats, "batch_size": 1}, cfg.grid)
            scores.add(depth.numpy(), item["depths"][None].numpy(), item["categories"][None].numpy(), None,
                       item["observable"][None].numpy())  # fmt: skip
        s = scores.summary()
        return s["total_accuracy"], s["observable_accuracy"], s["observable_share"]

    rows = {
        "frame 0, history the frame repeated": score(firsts),
        "frame 0, history slots zeroed": score(firsts, zeroed),
        "the next sample, its real history": score(nexts),
        "the next sample, its history replaced by its current frame": score(nexts, repeated),
    }
    print("| samples | all directions | observable directions | observable share |")
    print("|---|---|---|---|")
    for name, (total, observable, share) in rows.items():
        print(f"| {name} | {100 * total:.1f}% | {100 * observable:.1f}% | {100 * share:.1f}% |")
    with torch.no_grad():
        weights = [[float(net.attention_weights(change(as_training_sample(s, cfg.grid)["stats"][None])).mean())
                    for s in nexts] for change in (lambda x: x, repeated)]  # fmt: skip
    print(f"mean SAM weight: real history {np.mean(weights[0]):.3f}, the frame repeated {np.mean(weights[1]):.3f}")


if __name__ == "__main__":
    main()
