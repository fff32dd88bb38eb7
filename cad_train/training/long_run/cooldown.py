"""A candidate from a cooldown: a short branch of the run whose learning rate decays to zero.

The run trains at a constant rate without an end (its running average is the everyday candidate).
A constant rate keeps the weights moving around the loss's floor; decaying it settles them there,
as the last part of a warmup-stable-decay schedule does. `cad-train run NAME --cooldown SAMPLES
--candidate OUT` loads the run's state, trains SAMPLES more on the worlds after its cursor with
the rate falling linearly from the run's to zero, and writes the running average it ends with
(carried on from the run's; `weights="raw"`: the weights themselves). The run's own state is not
touched: its next session goes on at the constant rate from where it was, and a later cooldown
branches from there.

The branch waits for a full sample pool before its first step. A run's pool is not kept in its
state, so a branch that started at `start_pool` took its first steps, at nearly the full rate, on
a few worlds (stop 43: its raw weights read -96 noise units on the scorecard).
"""

from __future__ import annotations

import logging
import math
import time
from pathlib import Path

import torch

from cad_train.training.devices import resolve_device
from cad_train.training.long_run.run import (
    RUNS,
    LongRun,
    SessionLimits,
    next_batch,
    open_run,
    open_stream,
    stop_on_signals,
    validation_samples,
)
from cad_train.training.long_run.stream import SamplePool, WorldProducers

log = logging.getLogger(__name__)


def cooldown_rate(base: float, step: int, steps: int) -> float:
    """The rate of a cooldown's step `step` of `steps`: from `base` down to zero, linearly."""
    return base * (1.0 - step / steps)


def fill_pool(pool: SamplePool, producers: WorldProducers, stop: dict) -> None:
    """Adds the world workers' samples to `pool` until it is full (or a stop is asked)."""
    log.info("cooldown: filling the sample pool (%d samples) before the first step", pool.capacity)
    started = time.monotonic()
    while len(pool) < pool.capacity and not stop["now"]:
        pool.add(producers.take(timeout=5.0))
    log.info("cooldown: the pool holds %d samples after %.0f s", len(pool), time.monotonic() - started)


def cooldown(
    name: str, samples: int, out: Path, limits: SessionLimits | None = None, root: Path = RUNS,
    weights: str = "average",
) -> dict:  # fmt: skip
    """Trains a branch of run `name` for `samples` samples at a rate decaying to zero, from a full
    sample pool, and writes its running average (or its `weights` "raw") to `out` (a cad-train
    checkpoint); returns the validation scores of what it wrote."""
    if weights not in ("average", "raw"):
        raise ValueError(f"weights: average or raw, got {weights!r}")
    limits = limits or SessionLimits()
    folder, settings, resuming = open_run(name, None, root)
    if not resuming:
        raise FileNotFoundError(f"{folder} has no state.pt yet: train the run before cooling it down")
    if limits.threads:
        torch.set_num_threads(limits.threads)
    run = LongRun(folder, settings, resolve_device(limits.device))
    run.load()
    start = dict(run.counters)
    batch_size = settings.preset.train.batch_size
    steps = max(1, math.ceil(samples / batch_size))
    pool, producers = open_stream(run, limits)
    started, done = time.monotonic(), 0
    with stop_on_signals() as stop:
        try:
            val = validation_samples(settings)
            fill_pool(pool, producers, stop)
            while done < steps and not stop["now"]:
                batch = next_batch(pool, producers, settings)
                if batch is None:
                    continue
                run.step(batch, lr=cooldown_rate(settings.preset.train.lr, done, steps))
                done += 1
                if done % 200 == 0:
                    log.info("cooldown: %d of %d steps, %.1f samples/s", done, steps,
                             done * batch_size / (time.monotonic() - started))  # fmt: skip
        finally:
            producers.close()
    if done < steps:
        raise RuntimeError(f"cooldown stopped after {done} of {steps} steps: no candidate written")
    if weights == "raw":
        run.ema.load_state_dict(run.model.state_dict())  # validate() scores the average
    scores = run.validate(val)
    extra = {"cooldown_from_samples": start["samples"], "cooldown_samples": done * batch_size}
    run.candidate(out, weights, extra)
    log.info("cooldown of %s from %d samples: %s", name, start["samples"], scores)
    return scores
