"""The node in real time: 300 clouds at 10 Hz while roscore, `rosbag play` and `rosbag record` run
on the same machine, for a VLP-16 bag and an HDL-64E bag (cad-sim street scenes).

    python -m benchmarks.bench_node_realtime [--frames 300] [--model models/cad_cpu_sim.pt]
        [--threads N] [--busy N] [--sensors VLP-16,HDL-64E]

--busy N keeps N processes spinning on the CPU during the runs, as a robot's other software would.

The bag plays at its own rate (10 Hz, --clock) into `rosrun cad_layer cad_costmap_node`, which
publishes cad/scan, cad/grid and cad/border; `rosbag record` records those and /diagnostics. From
the node's last /diagnostics: clouds received, published and dropped (a cloud arriving while the
previous one is still being processed replaces the waiting one: dropped_while_busy), and the
receipt-to-publish latency median and 95th percentile over all clouds. The node's resident memory
(VmRSS, VmHWM) is read from /proc at the end. Reference in this process: `CADModel.infer` on the
same clouds (median ms), so the node's overhead shows as the ratio.
"""

from __future__ import annotations

import argparse
import contextlib
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from benchmarks.bench_node_latency import offline_ms
from benchmarks.machine import cpu_summary
from benchmarks.timing import status_kib
from cad_layer.model import SHIPPED_MODEL, CADModel
from cad_train.common.ros_processes import handled_every_cloud, node, play, record, roscore, wait_for_diagnostics
from cad_train.data.bags import read_messages
from cad_train.data.kitti import Sequence
from cad_train.sim.generate import SequenceConfig, generate_sequence

SENSORS = {"VLP-16": "vlp16", "HDL-64E": "hdl64"}
OUTPUTS = ["/cad/scan", "/cad/grid", "/cad/border", "/diagnostics"]


def memory_kib(pid: int) -> dict[str, int]:
    """VmRSS and VmHWM of the node: the process rosrun started, or its python child."""
    for candidate in [pid, *children(pid)]:
        try:
            if b"python" in Path(f"/proc/{candidate}/cmdline").read_bytes():
                return {k: status_kib(k, candidate) for k in ("VmRSS", "VmHWM")}
        except FileNotFoundError:
            continue
    return {"VmRSS": -1, "VmHWM": -1}


def children(pid: int) -> list[int]:
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except (FileNotFoundError, IndexError):
            continue
        if int(fields[1]) == pid:
            found.append(int(stat.parent.name))
    return found


@contextlib.contextmanager
def busy_cores(count: int):
    """`count` processes spinning on the CPU: the other software of a robot, at its worst."""
    spinners = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(count)]
    try:
        yield
    finally:
        for p in spinners:
            p.kill()
            p.wait()


def run_node(model: Path, bag: Path, folder: Path, frames: int, threads: int = 0) -> dict:
    recorded = folder / f"{bag.stem}_out.bag"
    with roscore() as env:
        subprocess.run(["rosparam", "set", "use_sim_time", "true"], env=env, check=True)
        params = {"model_path": model, "diagnostics_period": 0.5, **({"threads": threads} if threads else {})}
        with node(env, folder / f"{bag.stem}.log", params) as process, record(env, recorded, OUTPUTS):
            play(env, bag, 1.0, timeout=frames / 10 + 120)
            wait_for_diagnostics(env, handled_every_cloud, 60, "the node to handle every cloud")
            memory = memory_kib(process.pid)
    values = {kv.key: kv.value for kv in read_messages(recorded, "/diagnostics")[-1].status[0].values}
    scans = len(read_messages(recorded, "/cad/scan"))
    keys = ("received", "published", "dropped_while_busy", "latency_ms_median", "latency_ms_p95")
    return {**{k: float(values.get(k, "nan")) for k in keys}, "scans_recorded": scans, **memory}


def main() -> None:
    print(cpu_summary())
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--frames", type=int, default=300)
    parser.add_argument("--model", type=Path, default=SHIPPED_MODEL)
    parser.add_argument("--threads", type=int, default=0, help="the node's ~threads (0: its default)")
    parser.add_argument("--busy", type=int, default=0, help="processes spinning on the CPU meanwhile")
    parser.add_argument("--sensors", default=",".join(SENSORS), help="of " + ", ".join(SENSORS))
    args = parser.parse_args()
    model = CADModel.load(args.model)
    print(f"{args.model.name}: backend {model.backend_name}; {args.frames} clouds at 10 Hz per bag; node threads "
          f"{args.threads or 'default'}; {args.busy} busy processes")  # fmt: skip
    print(
        "| bag | points/cloud | offline infer median ms | received | published | dropped | "
        "latency median ms | p95 ms | median / offline | node RSS MiB (peak) |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for label in args.sensors.split(","):
            sensor = SENSORS[label]
            bag = folder / f"{sensor}.bag"
            config = SequenceConfig(scenario="street", seed=77, frames=args.frames, sensor=sensor, sequence=sensor)
            generate_sequence(config, folder, bag)
            seq = Sequence(folder / "sequences" / sensor)
            points = statistics.mean(len(seq.scan(i)) for i in range(3))
            offline = statistics.median(offline_ms(model, seq, 20))
            with busy_cores(args.busy):
                r = run_node(args.model, bag, folder, args.frames, args.threads)
            print(
                f"| {label} | {points:.0f} | {offline:.1f} | {r['received']:.0f} | {r['published']:.0f} "
                f"({r['scans_recorded']} recorded) | {r['dropped_while_busy']:.0f} | {r['latency_ms_median']:.1f} | "
                f"{r['latency_ms_p95']:.1f} | {r['latency_ms_median'] / offline:.2f} | "
                f"{r['VmRSS'] / 1024:.0f} ({r['VmHWM'] / 1024:.0f}) |"
            )
            bag.unlink()


if __name__ == "__main__":
    main()
