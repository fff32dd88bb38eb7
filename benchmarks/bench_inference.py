"""Inference at the paper's grid (128 x 384, f = 4): pillarize, model and decode, per backend, with
the previous path (the paper's architecture on per-point features, TorchScript) as the reference in
the same process.

    python -m benchmarks.bench_inference [--model models/cad_cpu_sim.pt ...] [--repeats 30] [--cloud scan.bin]

Inputs: 5-frame stacks of HDL-64E size (5 x 120k points) and VLP-16 size (5 x ~30k), from the beam
model of benchmarks.bench_pillarize (--cloud: a real KITTI .bin for every frame as a third input).
The process keeps the threads it is given (2 cores here). Reported: median ms of the input step
(pillar statistics, or per-point pillarization for the reference), of the network on its backend,
of decoding, and of `CADModel.infer` as a whole; and which backend `auto` picks.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import torch

from benchmarks.bench_node_latency import paper_model
from benchmarks.bench_pillarize import make_inputs
from benchmarks.machine import cpu_summary
from benchmarks.timing import median_ms
from cad_layer import pillar_stats, pillarize
from cad_layer.backends import BACKENDS
from cad_layer.decode import decode
from cad_layer.ground import Mount
from cad_layer.model import SHIPPED_MODEL, CADModel


def stages(model: CADModel, frames, poses, mount: Mount, repeats: int) -> dict[str, float]:
    grid, model_frame = model.grid, mount.model_frame()
    if model.input_kind == "pillar_stats":

        def stats_now():
            return pillar_stats(frames, poses, grid, model_frame, model.stats_layout)

        stats = stats_now()
        inputs = median_ms(stats_now, repeats)
        logits = torch.from_numpy(model.backend.run(stats[None]))
        network = median_ms(lambda: model.backend.run(stats[None]), repeats)
    else:
        batch = pillarize(frames, poses, grid, model_frame)
        features, index = torch.from_numpy(batch.features), torch.from_numpy(batch.pillar_index)
        inputs = median_ms(lambda: pillarize(frames, poses, grid, model_frame), repeats)
        with torch.no_grad():
            logits = model.module(features, index, 1)
            network = median_ms(lambda: model.module(features, index, 1), repeats)
    decoding = median_ms(lambda: decode(logits, grid, model.meta.decode_quantile), repeats)  # as infer decodes
    total = median_ms(lambda: model.infer(frames, poses, mount), repeats)
    return {"inputs": inputs, "network": network, "decode": decoding, "total": total}


def main() -> None:
    print(cpu_summary())
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--model", type=Path, action="append", help="a model file (repeat it to compare several "
                        "in one process); default: the shipped one")  # fmt: skip
    parser.add_argument("--repeats", type=int, default=30)
    parser.add_argument("--cloud", help="a KITTI .bin scan used for all five frames, as a third input")
    args = parser.parse_args()
    inputs = {"5 x 120k (HDL-64E)": make_inputs("HDL-64E", None), "5 x 30k (VLP-16)": make_inputs("VLP-16", None)}
    if args.cloud:
        inputs[f"5 x {Path(args.cloud).name}"] = make_inputs("HDL-64E", args.cloud)
    heights = {"5 x 30k (VLP-16)": 0.8}
    models = {}
    for path in args.model or [SHIPPED_MODEL]:
        auto = CADModel.load(path)
        timings = ", ".join(f"{k} {v:.1f}" for k, v in auto.backend_timings.items())
        print(f"torch {torch.__version__}, {torch.get_num_threads()} threads; {path.name}: auto picks "
              f"{auto.backend_name} (load-time medians, ms: {timings}); statistics {auto.stats_layout}")  # fmt: skip
        for name in BACKENDS:
            try:
                models[f"{path.stem} / {name}"] = CADModel.load(path, backend=name)
            except ValueError as error:
                print(f"({name}: {error})")
    with tempfile.TemporaryDirectory() as tmp:
        models["reference: paper arch 128 x 384 / torchscript"] = CADModel.load(paper_model(Path(tmp)))
        print("| input | model / backend | inputs ms | network ms | decode ms | infer total ms | vs reference |")
        print("|---|---|---|---|---|---|---|")
        for label, (frames, poses) in inputs.items():
            mount = Mount(heights.get(label, 1.73))
            # The reference takes about a second per call: a few repeats say as much.
            rows = {
                name: stages(m, frames, poses, mount, 3 if name.startswith("reference") else args.repeats)
                for name, m in models.items()
            }
            reference = rows["reference: paper arch 128 x 384 / torchscript"]["total"]
            for name, r in rows.items():
                print(
                    f"| {label} | {name} (backend {models[name].backend_name}) | {r['inputs']:.1f} | "
                    f"{r['network']:.1f} | {r['decode']:.2f} | {r['total']:.1f} | {reference / r['total']:.1f}x |"
                )
    print(f"frames kept per input: {', '.join(f'{k}: {sum(len(f) for f in v[0])} points' for k, v in inputs.items())}")


if __name__ == "__main__":
    main()
