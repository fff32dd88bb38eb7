"""OpenVINO's request.infer with and without share_inputs on one compiled network (cad_layer.backends
uses share_inputs: the 7 MB of statistics are read in place, not copied):

    python -m benchmarks.bench_openvino_inputs [--model MODEL.pt] [--repeats 40] [--rounds 3]

The model's ONNX is compiled once (2 threads, latency hint, as the runtime does); each round times
`repeats` calls of each variant on four fresh input arrays in turn (as each cloud brings a new
one), the variants alternating. Reported: median ms per round, and whether the outputs are equal.
"""

from __future__ import annotations

import argparse
import time
import zipfile
from pathlib import Path

import numpy as np

from benchmarks.machine import cpu_summary
from cad_layer.model import ONNX_FILE, SHIPPED_MODEL, CADModel


def main() -> None:
    import openvino

    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--model", type=Path, default=SHIPPED_MODEL)
    parser.add_argument("--repeats", type=int, default=40)
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    print(cpu_summary())
    shape = (1, *CADModel.load(args.model, backend="torchscript").stats_shape)
    with zipfile.ZipFile(args.model) as archive:
        names = [n for n in archive.namelist() if n.endswith(f"extra/{ONNX_FILE}")]
        if not names:
            raise SystemExit(f"{args.model} carries no ONNX: it runs on TorchScript only")
        onnx = archive.read(names[0])
    core = openvino.Core()
    compiled = core.compile_model(core.read_model(onnx, b""), "CPU",
                                  {"INFERENCE_NUM_THREADS": "2", "PERFORMANCE_HINT": "LATENCY"})  # fmt: skip
    request = compiled.create_infer_request()
    rng = np.random.default_rng(0)
    inputs = [rng.random(shape, dtype=np.float32) for _ in range(4)]

    def median_ms(share: bool) -> float:
        times = []
        for k in range(args.repeats):
            start = time.perf_counter()
            request.infer({0: inputs[k % 4]}, share_inputs=share)
            times.append(1e3 * (time.perf_counter() - start))
        return float(np.median(times))

    for share in (False, True):
        median_ms(share)  # warm-up
    print(f"{args.model.name}: input {shape}, {args.repeats} calls per variant and round")
    for r in range(args.rounds):
        copied, shared = median_ms(False), median_ms(True)
        print(f"round {r + 1}: copied {copied:.2f} ms, shared {shared:.2f} ms ({copied - shared:+.2f} ms)")
    a = next(iter(request.infer({0: inputs[0]}).values())).copy()
    b = next(iter(request.infer({0: inputs[0]}, share_inputs=True).values()))
    print(f"outputs equal: {np.array_equal(a, b)}")


if __name__ == "__main__":
    main()
