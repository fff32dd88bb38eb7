"""Soak: cad_costmap_node under a steady stream for a long time (issue 14, part 3).

    python -m benchmarks.soak_node [--minutes 30] [--rate 20] [--sensor hdl64] [--out out/soak]

A fresh roscore, the node (rosrun) and a live LiDAR (tests/ros_cloud_source.py: cad-sim clouds
of the sensor with tf, wall time) run together. Every `--sample` s this process reads the node's
resident memory (VmRSS) and thread count from /proc; the source logs every scan's latency (its
receipt minus the cloud's stamp: transport, conversion, inference, publication); /diagnostics gives
the node's counters. Written to OUT: samples.csv, scans.csv, diagnostics.json, node.log,
summary.json and soak.png (memory and latency against time). The verdict, printed and in the
summary, uses what comes after `--warmup` s: the median RSS of the last window within 5% of that of
the first window after the warm-up,
latency p95 per window within a factor 2 of each other, no cloud in flight beyond the one-slot mailbox, no exception.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np

from benchmarks.timing import status_kib
from cad_train.common.ros_processes import in_flight, node, roscore

SOURCE = Path(__file__).resolve().parents[1] / "tests" / "ros_cloud_source.py"
RSS_TOLERANCE = 0.05  # the "flat within 5%"
LATENCY_SPREAD = 2.0  # the highest window p95 over the lowest: stable, or a backlog building


def sample_node(pid: int, period: float, stop: threading.Event, rows: list) -> None:
    start = time.time()
    while not stop.wait(period):
        try:
            rows.append((time.time() - start, status_kib("VmRSS", pid), status_kib("Threads", pid)))
        except (FileNotFoundError, KeyError, ProcessLookupError):
            return  # the node is gone; the verdict says so


def window_stats(times: np.ndarray, values: np.ndarray, edges: np.ndarray) -> list[dict]:
    out = []
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        v = values[(times >= lo) & (times < hi)]
        if v.size:
            out.append({"from_s": float(lo), "to_s": float(hi), "n": int(v.size),
                        **{f"p{q}": float(np.percentile(v, q)) for q in (50, 95, 99)}})  # fmt: skip
    return out


def verdict(samples: np.ndarray, scans: np.ndarray, diagnostics: list[dict], log: str, warmup: float,
            window: float) -> dict:  # fmt: skip
    """The soak's figures and whether each criterion holds (samples: t, RSS KiB, threads; scans:
    t, latency ms)."""
    after = samples[samples[:, 0] >= warmup]
    if not len(after):
        return {"ok": False, "reason": "no memory sample after the warm-up: the node stopped"}
    end = float(samples[-1, 0])
    # Each cloud allocates and frees megabytes, so single samples swing by 10%: compare the median of
    # the first window after the warm-up with that of the last.
    first = after[after[:, 0] < warmup + window, 1]
    last_window = after[after[:, 0] >= max(warmup, end - window), 1]
    base = float(np.median(first))
    first_threads = after[after[:, 0] < warmup + window, 2].max()
    growth = float(np.median(last_window) / base - 1)
    edges = np.arange(warmup, end + window, window)
    windows = window_stats(scans[:, 0], scans[:, 1], edges) if len(scans) else []
    last = {k: int(float(v)) for k, v in diagnostics[-1].items() if k not in ("time", "level", "message")
            and "latency" not in k} if diagnostics else {}  # fmt: skip
    # Clouds in flight: taken into the mailbox and neither published nor dropped yet (at most the one
    # being inferred and the one waiting). Read from every summary: a queue would show as growth.
    flying = [in_flight(d) for d in diagnostics]
    exceptions = log.count("Traceback") + last.get("failed", 0)
    p95 = [w["p95"] for w in windows]
    figures = {
        "duration_s": end,
        "rss_mib_after_warmup": float(base / 1024),
        "rss_mib_last_window": float(np.median(last_window) / 1024),
        "rss_mib_max": float(after[:, 1].max() / 1024),
        "rss_growth": growth,
        "threads": [int(after[:, 2].min()), int(after[:, 2].max())],
        "scans": int(len(scans)),
        "latency_windows": windows,
        "latency_p95_spread": float(max(p95) / min(p95)) if p95 else float("nan"),
        "max_in_flight": max(flying) if flying else -1,
        "exceptions": exceptions,
        "counters": last,
    }
    checks = {
        "rss_flat": growth <= RSS_TOLERANCE,
        "no_queue": 0 <= figures["max_in_flight"] <= 2,
        "no_exception": exceptions == 0,
        # rospy starts and ends a thread per connection: no more threads at the end than at the start
        "threads_flat": bool(after[after[:, 0] >= max(warmup, end - window), 2].max() <= first_threads),
        "latency_stable": len(p95) > 0 and figures["latency_p95_spread"] <= LATENCY_SPREAD,
    }
    return {**figures, "checks": checks, "ok": all(checks.values())}


def plot(samples: np.ndarray, scans: np.ndarray, summary: dict, path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (top, bottom) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    top.plot(samples[:, 0] / 60, samples[:, 1] / 1024, color="tab:blue")
    top.axvline(summary["warmup_s"] / 60, color="grey", linestyle=":", label="end of warm-up")
    base = summary["rss_mib_after_warmup"]
    top.axhspan(base, base * (1 + RSS_TOLERANCE), color="tab:green", alpha=0.15,
                label="median of the first window after warm-up, +5%")  # fmt: skip
    top.set_ylabel("node RSS (MiB)")
    top.legend(loc="lower right")
    bottom.plot(scans[:, 0] / 60, scans[:, 1], ".", color="tab:orange", alpha=0.3, markersize=2)
    for w in summary["latency_windows"]:
        mid = (w["from_s"] + w["to_s"]) / 120
        bottom.plot(mid, w["p50"], "o", color="black", markersize=3)
        bottom.plot(mid, w["p95"], "^", color="tab:red", markersize=3)
    bottom.set_ylabel("latency (ms): scans, p50 (o), p95 (^)")
    bottom.set_xlabel("minutes")
    bottom.set_yscale("log")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def soak(out: Path, minutes: float, rate: float, sensor: str, warmup: float, window: float, sample: float,
         params: dict) -> dict:  # fmt: skip
    out.mkdir(parents=True, exist_ok=True)
    seconds = 60 * minutes
    rows: list = []
    stop = threading.Event()
    with roscore() as env, node(env, out / "node.log", {"diagnostics_period": 1.0, **params}) as process:
        sampler = threading.Thread(target=sample_node, args=(process.pid, sample, stop, rows), daemon=True)
        source = [sys.executable, str(SOURCE), "soak", str(out / "scans.csv"), "--seconds", str(seconds),
                  "--rate", str(rate), "--sensor", sensor]  # fmt: skip
        started = time.time()
        sampler.start()
        run = subprocess.run(source, env=env, capture_output=True, text=True, timeout=seconds + 300)
        stop.set()
        sampler.join()
    if run.returncode != 0:
        raise RuntimeError(f"the cloud source failed: {run.stderr[-2000:]}")
    samples = np.asarray(rows, np.float64).reshape(-1, 3)
    scans = np.loadtxt(out / "scans.csv", delimiter=",", skiprows=1, ndmin=2)
    if len(scans):
        scans[:, 0] -= started
    diagnostics = json.loads((out / "scans_diagnostics.json").read_text())
    summary = {
        "rate_hz": rate, "sensor": sensor, "warmup_s": warmup, "window_s": window, "params": params,
        "source": run.stdout.strip(),
        **verdict(samples, scans, diagnostics, (out / "node.log").read_text(), warmup, window),
    }  # fmt: skip
    np.savetxt(out / "samples.csv", samples, delimiter=",", header="t_s,rss_kib,threads", comments="", fmt="%.3f")
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    if len(samples) and len(scans):
        plot(samples, scans, summary, out / "soak.png", f"cad_costmap_node soak: {sensor} at {rate:g} Hz")
    return summary


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--minutes", type=float, default=30.0)
    parser.add_argument("--rate", type=float, default=20.0)
    parser.add_argument("--sensor", default="hdl64")
    parser.add_argument("--warmup", type=float, default=120.0, help="s left out of the verdict")
    parser.add_argument("--window", type=float, default=60.0, help="s per latency window")
    parser.add_argument("--sample", type=float, default=2.0, help="s between memory samples")
    parser.add_argument("--threads", type=int, default=0, help="the node's ~threads (0: its default)")
    parser.add_argument("--out", type=Path, default=Path("out/soak"))
    args = parser.parse_args()
    params = {"threads": args.threads} if args.threads else {}
    s = soak(args.out, args.minutes, args.rate, args.sensor, args.warmup, args.window, args.sample, params)
    print(f"{s['source']}; node RSS (medians) {s['rss_mib_after_warmup']:.0f} MiB after warm-up, "
          f"{s['rss_mib_last_window']:.0f} in the last window "
          f"({100 * s['rss_growth']:+.1f}%), max {s['rss_mib_max']:.0f}; "
          f"threads {s['threads']}, max in flight {s['max_in_flight']}, "
          f"exceptions {s['exceptions']}")  # fmt: skip
    print("| window (min) | scans | latency p50 ms | p95 ms | p99 ms |")
    print("|---|---|---|---|---|")
    for w in s["latency_windows"]:
        print(f"| {w['from_s'] / 60:.1f}-{w['to_s'] / 60:.1f} | {w['n']} | {w['p50']:.1f} | {w['p95']:.1f} | "
              f"{w['p99']:.1f} |")  # fmt: skip
    print(f"counters: {s['counters']}")
    print(f"checks: {s['checks']} -> {'PASS' if s['ok'] else 'FAIL'}; figures in {args.out}")
    raise SystemExit(0 if s["ok"] else 1)


if __name__ == "__main__":
    main()
