"""Inference backends for models on per-pillar statistics: TorchScript, ONNX Runtime, OpenVINO.

All take the statistics (1, f+1, N_r, N_phi, S) float32 and return logits (1, N_phi, N_r). The
model file carries TorchScript and ONNX of the same network (cad_train.training.export); `pick_fastest`
times the backends that are installed on this machine and keeps the fastest (docs/cpu_realtime.md).
OpenVINO runs at its default precision: bfloat16 where the CPU has bf16 units (AMX, AVX512-BF16),
float32 elsewhere; the tests bound how far each backend's depths may move from TorchScript's.
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import torch

log = logging.getLogger(__name__)
BACKENDS = ("torchscript", "onnxruntime", "openvino")


@dataclass
class Backend:
    name: str  # one of BACKENDS, with the precision where it is not float32
    run: Callable[[np.ndarray], np.ndarray]


def default_threads() -> int:
    """Intra-op threads: the cores this process may use, at most 4 (more does not pay at this size)."""
    return max(1, min(len(os.sched_getaffinity(0)), 4))


def shared_threads() -> int:
    """Intra-op threads for a process that shares the CPU (the ROS node on a robot): half the cores,
    at least 1, at most 4. A pool as wide as the machine waits at every parallel step for a thread
    that another process has pushed off its core: with one core of two busy, the node's median
    latency went from 74 ms on one thread to 1037 ms on two (docs/benchmarks.md)."""
    return max(1, min(len(os.sched_getaffinity(0)) // 2, 4))


def torchscript_backend(module: torch.jit.ScriptModule, device: torch.device) -> Backend:
    frozen = torch.jit.freeze(module.eval())  # constants folded, BatchNorm into the convolutions

    def run(stats: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            return frozen(torch.from_numpy(stats).to(device)).cpu().numpy()

    return Backend("torchscript", run)


def onnxruntime_backend(onnx: bytes, threads: int) -> Backend:
    import onnxruntime

    options = onnxruntime.SessionOptions()
    options.intra_op_num_threads, options.inter_op_num_threads = threads, 1
    # No busy-waiting between runs: the node shares its cores with the ROS graph.
    options.add_session_config_entry("session.intra_op.allow_spinning", "0")
    session = onnxruntime.InferenceSession(onnx, options, providers=["CPUExecutionProvider"])
    return Backend("onnxruntime", lambda stats: session.run(None, {"stats": stats})[0])


def openvino_backend(onnx: bytes, threads: int) -> Backend:
    import openvino

    core = openvino.Core()
    compiled = core.compile_model(
        core.read_model(onnx, b""), "CPU", {"INFERENCE_NUM_THREADS": str(threads), "PERFORMANCE_HINT": "LATENCY"}
    )
    precision = compiled.get_property("INFERENCE_PRECISION_HINT").get_type_name()  # f32, bf16, f16
    request = compiled.create_infer_request()

    def run(stats: np.ndarray) -> np.ndarray:
        # share_inputs: the request reads the caller's array in place instead of copying its 7 MB
        # (about 1 ms of the VLP-16 path's 13 here); infer is synchronous, so the array outlives it.
        return next(iter(request.infer({0: stats}, share_inputs=True).values()))

    return Backend("openvino" if precision == "f32" else f"openvino-{precision}", run)


def make_backends(
    names: tuple[str, ...], module: torch.jit.ScriptModule, onnx: bytes | None, device: torch.device, threads: int
) -> tuple[list[Backend], dict[str, str]]:
    """The named backends that can run here, and why each other one cannot (a missing package, no
    ONNX in the file, a GPU device, an ONNX the runtime refuses)."""
    made, skipped = [], {}
    for name in names:
        if name == "torchscript":
            made.append(torchscript_backend(module, device))
        elif onnx is None:
            skipped[name] = "the model file carries no ONNX"
        elif device.type != "cpu":
            skipped[name] = "it runs on the CPU only"
        else:
            try:
                made.append(
                    onnxruntime_backend(onnx, threads) if name == "onnxruntime" else openvino_backend(onnx, threads)
                )
            except ImportError:
                skipped[name] = "its package is not installed"
            except Exception as error:  # a corrupt or unsupported ONNX: say so, run on the others
                skipped[name] = f"it refused the model's ONNX: {str(error).splitlines()[0][:200]}"
                log.warning("backend %s: %s", name, skipped[name])
    return made, skipped


def median_ms(backend: Backend, example: np.ndarray, repeats: int) -> float:
    for _ in range(3):  # warm-up: the first runs compile, profile (TorchScript) and allocate
        backend.run(example)
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        backend.run(example)
        times.append(1e3 * (time.perf_counter() - start))
    return float(np.median(times))


def pick_fastest(backends: list[Backend], example: np.ndarray, repeats: int = 5) -> tuple[Backend, dict[str, float]]:
    timings = {b.name: median_ms(b, example, repeats) for b in backends}
    best = min(backends, key=lambda b: timings[b.name])
    log.info("inference backend %s (median ms: %s)", best.name, {k: round(v, 2) for k, v in timings.items()})
    return best, timings
