"""The CPU-first network's variants, alone, on ONNX Runtime and OpenVINO (float32 unless the CPU
has bf16 units), against v4 (the full-resolution stem) in the same process:

    python -m benchmarks.bench_cpu_networks [--repeats 80] [--threads 2]

Each variant is config/runs/cpu_rt_half.yaml's network with some settings changed, random weights
(speed does not depend on them), one sample of 5 frames at 128 x 384, exported as the runtime runs
it (planar statistics for the half stem). The variants run in turns, one call each per round, so a
machine whose speed drifts during the run slows them alike. Medians, ms, and the ratio to v4.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import yaml

from benchmarks.machine import cpu_summary
from cad_layer.backends import onnxruntime_backend, openvino_backend
from cad_train.reports.scorecard import CONFIGS
from cad_train.training.config import CADConfig
from cad_train.training.export import stats_example, to_onnx
from cad_train.training.model import build_model

VARIANTS = {  # name: model settings over the run's
    "v4: full-resolution stem (reference)": {"stem": "full", "pillar_channels": 16},
    "half stem, pillar_channels 16": {"pillar_channels": 16},
    "half stem (cpu_rt_half)": {},
    "half stem, deep stages 24 / 48 / 96": {"deep_channels": [24, 48, 96]},
    "half stem, one block per deep stage": {"deep_blocks": [1, 1, 1]},
}


def main() -> None:
    print(cpu_summary())
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=80)
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args()
    preset = yaml.safe_load((CONFIGS / "runs" / "cpu_rt_half.yaml").read_text())["preset"]
    runs, sizes = {}, {}
    for name, changes in VARIANTS.items():
        cfg = CADConfig(**(preset | {"model": preset["model"] | changes}))
        net = build_model(cfg.grid, cfg.model).eval()
        sizes[name] = sum(p.numel() for p in net.parameters())
        onnx, example = to_onnx(net, cfg), stats_example(cfg).numpy()
        for backend in (onnxruntime_backend(onnx, args.threads), openvino_backend(onnx, args.threads)):
            runs[(name, backend.name)] = lambda run=backend.run, x=example: run(x)
    times = {key: [] for key in runs}
    for run in runs.values():  # warm-up: the first runs allocate and compile
        for _ in range(3):
            run()
    for _ in range(args.repeats):
        for key, run in runs.items():
            start = time.perf_counter()
            run()
            times[key].append(1e3 * (time.perf_counter() - start))
    medians = {key: float(np.median(v)) for key, v in times.items()}
    reference = next(iter(VARIANTS))
    print(f"{args.threads} threads, {args.repeats} rounds")
    print("| network | parameters | backend | median ms | vs v4 |")
    print("|---|---|---|---|---|")
    for (name, backend), ms in medians.items():
        ratio = ms / medians[(reference, backend)]
        print(f"| {name} | {sizes[name] / 1e3:.0f}k | {backend} | {ms:.1f} | {ratio:.2f} |")


if __name__ == "__main__":
    main()
