"""Training throughput per preset: the shipped CPU-first preset against the paper's architecture
and the previous shipped preset, in the same process, on the same cad-sim samples.

    python -m benchmarks.bench_train [--steps 12] [--presets cpu_rt paper cpu_v2]

Samples are VLP-16 street frames with 4 history frames (5 x ~25k points). Reported per preset:
the data side (reading one sample and making the network's input: pillar statistics or per-point
features), the median optimiser step (forward, CADLoss, backward, AdamW) on ready batches, and the
end-to-end rate through `cad-train fit`'s own DataLoader (its workers and batch size, data and steps
sharing the machine's cores), which is the figure the 15 samples/s target is about.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import torch

from benchmarks.machine import cpu_summary
from cad_train.data.samples import CADDataset, Collate
from cad_train.data.selection import select
from cad_train.sim.generate import SequenceConfig, generate_sequence
from cad_train.training.config import CADConfig
from cad_train.training.devices import place
from cad_train.training.loaders import make_loader, training_set
from cad_train.training.losses import semi_supervised_loss
from cad_train.training.model import build_model, input_kind, run_model


def prepared(cfg: CADConfig) -> tuple[torch.nn.Module, torch.optim.Optimizer]:
    torch.manual_seed(0)
    net = place(build_model(cfg.grid, cfg.model), input_kind(cfg.model), torch.device("cpu"))
    return net, torch.optim.AdamW(net.parameters(), lr=1e-3)


def train_step(cfg: CADConfig, net, opt, batch: dict) -> None:
    out = run_model(net, batch)
    loss = semi_supervised_loss(out, batch["labels"], batch["labeled"], 10.0, cfg.loss, cfg.model.head)
    opt.zero_grad()
    loss.backward()
    opt.step()


def step_ms(cfg: CADConfig, batches: list[dict], steps: int) -> float:
    net, opt = prepared(cfg)
    times = []
    for k in range(steps + 1):
        start = time.perf_counter()
        train_step(cfg, net, opt, batches[k % len(batches)])
        if k:  # the first step warms up
            times.append(time.perf_counter() - start)
    return 1000 * statistics.median(times)


def end_to_end_samples_per_s(cfg: CADConfig, data: CADDataset, steps: int) -> float:
    """Batches from fit's DataLoader, timed from the second batch (the workers' start-up excluded)."""
    net, opt = prepared(cfg)
    loader = make_loader(data, cfg, shuffle=True)
    seen, start = 0, None
    for k, batch in enumerate(loader):
        if k == 1:
            start, seen = time.perf_counter(), 0
        train_step(cfg, net, opt, batch)
        seen += batch["batch_size"]
        if k == steps:
            break
    return seen / (time.perf_counter() - start)


def main() -> None:
    print(cpu_summary())
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=12)
    parser.add_argument("--presets", nargs="+", default=["cpu_rt", "paper", "cpu_v2"])
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        generate_sequence(SequenceConfig(scenario="street", frames=40, seed=5), tmp)
        refs, _ = select([Path(tmp)], [])
        print(f"torch {torch.__version__}, {torch.get_num_threads()} threads")
        columns = ["preset", "grid", "input", "batch", "workers", "data ms/sample", "step ms (median)"]
        columns += ["step samples/s", "end-to-end samples/s"]
        print("| " + " | ".join(columns) + " |")
        print("|---|---|---|---|---|---|---|---|---|")
        for preset in args.presets:
            cfg = CADConfig.load(f"config/{preset}.yaml")
            kind = input_kind(cfg.model)
            data = training_set(refs, cfg)
            bs = cfg.train.batch_size
            start = time.perf_counter()
            samples = [data[i % len(data)] for i in range(2 * bs)]
            data_ms = 1000 * (time.perf_counter() - start) / len(samples)
            collate = Collate(data.grid, data.num_history)
            batches = [collate(samples[:bs]), collate(samples[bs:])]
            slow = preset == "paper"  # about 0.4 samples/s: fewer steps say as much
            ms = step_ms(cfg, batches, 2 if slow else args.steps)
            e2e = end_to_end_samples_per_s(cfg, data, 2 if slow else args.steps)
            g = cfg.grid
            print(
                f"| {preset} | {g.num_radial} x {g.num_directions} | {kind} | {bs} | {cfg.train.workers} | "
                f"{data_ms:.1f} | {ms:.0f} | {1000 * bs / ms:.1f} | {e2e:.1f} |"
            )


if __name__ == "__main__":
    main()
