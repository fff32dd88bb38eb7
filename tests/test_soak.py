"""The soak run (benchmarks/soak_node.py): its verdict on known series, a 2-minute soak against a
real roscore in make test, and the 30-minute one in make test-long (its figures: docs/reliability.md)."""

import numpy as np
import pytest

from benchmarks.soak_node import soak, verdict


def series(rss_growth: float = 0.0, backlog: bool = False, minutes: float = 4.0):
    t = np.arange(0, 60 * minutes, 2.0)
    rng = np.random.default_rng(0)
    rss = 500_000 * (1 + rss_growth * t / t[-1]) * (1 + 0.08 * rng.uniform(-1, 1, len(t)))  # 8% churn
    samples = np.stack([t, rss, np.full(len(t), 15)], axis=1)
    ts = np.arange(0, 60 * minutes, 0.1)
    latency = (50 + 10 * rng.uniform(0, 1, len(ts))) * (2 ** (ts / 60) if backlog else 1)  # doubling: a queue
    diagnostics = [{"received": str(k * 10), "published": str(k * 10 - (k if backlog else 1))} for k in range(1, 20)]
    return samples, np.stack([ts, latency], axis=1), diagnostics


def test_the_verdict_passes_churn_and_fails_a_leak_a_backlog_and_exceptions():
    ok = verdict(*series(), "", warmup=60, window=60)
    assert ok["ok"] and abs(ok["rss_growth"]) < 0.05 and ok["max_in_flight"] == 1
    leak = verdict(*series(rss_growth=0.2), "", warmup=60, window=60)
    assert not leak["checks"]["rss_flat"] and leak["rss_growth"] == pytest.approx(0.2 * 2.5 / 4, abs=0.04)
    backlog = verdict(*series(backlog=True), "", warmup=60, window=60)
    assert not backlog["checks"]["no_queue"] and not backlog["checks"]["latency_stable"]
    crashed = verdict(*series(), "Traceback (most recent call last)", warmup=60, window=60)
    assert not crashed["checks"]["no_exception"] and crashed["exceptions"] == 1


@pytest.mark.ros
def test_two_minutes_at_20_hz_of_hdl64_clouds_hold_memory_latency_and_queue(tmp_path):
    # Not shorter: with 20 s windows a clean minute read 10.5% RSS growth (single samples swing by 10%,
    # the window medians need about 30 s to settle), so the check would fail a node that does not leak.
    summary = soak(tmp_path, minutes=2, rate=20, sensor="hdl64", warmup=30, window=30, sample=1.0, params={})
    assert summary["checks"] == {k: True for k in summary["checks"]}, summary
    assert summary["scans"] > 100 and (tmp_path / "soak.png").stat().st_size > 10_000


@pytest.mark.ros
@pytest.mark.long
def test_thirty_minutes_at_20_hz_of_hdl64_clouds_hold_memory_latency_and_queue(tmp_path):
    summary = soak(tmp_path, minutes=30, rate=20, sensor="hdl64", warmup=120, window=120, sample=2.0, params={})
    assert summary["checks"] == {k: True for k in summary["checks"]}, summary
    assert summary["scans"] > 3000
