"""Training worlds by the thousand: world i of a run is drawn from (run seed, i) alone.

Each world is a short sequence (a few seconds of driving) of its own: a scene family with its own
layout seed, a sensor, platform, mount, tilt and driver artefacts (randomise.py, as benchmark v2
draws them), except for the car's body, which is drawn as a car is built (a roof under the rack,
a hood and trunk below it), not as one box at roof height: that box hid the road within 15 m of a
VLS-128 and taught that a region without returns is drivable (docs/simulator.md).

Seeds start at WORLD_SEED_BASE, far above every benchmark's (v1 and v2 use seeds below 10,000),
so no training world is a test world.
"""

from __future__ import annotations

import numpy as np

from cad_train.sim.generate import SequenceConfig
from cad_train.sim.randomise import randomised
from cad_train.sim.scenarios import FAMILIES

WORLD_SEED_BASE = 10_000_000
# The families training worlds are drawn from, fixed: a world's draw is (run seed, index) alone, so a
# family added to cad-sim (the loading dock, an unseen family for the auto-label study) joins a
# run only by an amendment, not by moving every later world's family.
FAMILY_NAMES = ("canal", "indoor_corridor", "park", "parking_lot", "stair_hall", "street", "trail")
assert set(FAMILY_NAMES) <= set(FAMILIES)
VALIDATION_STREAM = 1  # world streams of a run: 0 trains, 1 validates


def car_body(sensor_height: float, rng: np.random.Generator) -> tuple[tuple, tuple]:
    """(roof, hood) boxes around a roof-rack LiDAR, each (front, back, left, right, top below the sensor)."""
    # A rack holds the LiDAR 0.25-0.5 m over a roof that ends 0.4-0.9 m ahead of it (KITTI's HDL-64E
    # sees the road from about 4-6 m); the hood and trunk lie 0.75-1.1 m above the ground.
    roof_half_width = float(rng.uniform(0.65, 0.85))
    roof = (rng.uniform(0.4, 0.9), rng.uniform(0.6, 1.3), roof_half_width, roof_half_width, rng.uniform(0.25, 0.5))
    hood_height = float(rng.uniform(0.75, 1.1))  # above the ground
    hood_half_width = float(rng.uniform(0.8, 1.0))
    hood_top = max(sensor_height - hood_height, roof[4] + 0.2)
    hood = (rng.uniform(1.8, 2.8), rng.uniform(1.6, 2.6), hood_half_width, hood_half_width, hood_top)
    return tuple(round(float(v), 3) for v in roof), tuple(round(float(v), 3) for v in hood)


def van_body(sensor_height: float, rng: np.random.Generator) -> tuple[tuple, tuple]:
    """(roof, nose) boxes around a LiDAR on a van's or truck's flat roof, in car_body's form. The roof
    runs 1.5-3.0 m ahead of the sensor and 1.0-2.6 m behind it, 0.25-0.5 m below it: the road is
    hidden out to front x height / top, 4.5 m to beyond R ahead. What is to learn there is the kerb
    beside the van, judged by its height above the road the van stands on while that road is unseen
    (benchmark v2's VLS-128 street: a roof 2.73 m ahead, 0.35 m below a sensor 2.05 m up)."""
    half_width = float(rng.uniform(0.8, 1.0))
    roof = (rng.uniform(1.5, 3.0), rng.uniform(1.0, 2.6), half_width, half_width, rng.uniform(0.25, 0.5))
    nose_top = max(sensor_height - float(rng.uniform(0.9, 1.3)), roof[4] + 0.2)  # the bonnet, 0.9-1.3 m up
    nose = (roof[0] + rng.uniform(0.3, 0.9), roof[1], half_width, half_width, nose_top)
    return tuple(round(float(v), 3) for v in roof), tuple(round(float(v), 3) for v in nose)


STILL_SPEED = 0.02  # m/s: a robot that waits (4 cm over 2 s); a path needs a speed above 0


def drawn_world(
    run_seed: int, index: int, frames: tuple[int, int] = (12, 20), stream: int = 0, still_share: float = 0.0
) -> SequenceConfig:
    """World `index` of a run's stream: everything it needs, from its seed, as an explicit config.
    A `still_share` of the worlds have an ego that waits: its history frames show the scene from
    where it stands, as a robot's do at a crossing, and as the runtime's first clouds do (the
    frame repeated). With still_share 0 no number is drawn for it: older runs' worlds stay theirs."""
    if not 0.0 <= still_share <= 1.0:
        raise ValueError(f"still_share is a share in [0, 1], got {still_share}")
    if index < 0 or run_seed < 0:
        raise ValueError(f"world index and run seed must be >= 0, got {index}, {run_seed}")
    rng = np.random.default_rng([run_seed, stream, index, 11])
    scenario = FAMILY_NAMES[int(rng.integers(len(FAMILY_NAMES)))]
    seed = WORLD_SEED_BASE + int(rng.integers(0, 2**31 - WORLD_SEED_BASE))
    entry = randomised({"scenario": scenario, "seed": seed, "frames": int(rng.integers(frames[0], frames[1] + 1))})
    if entry["vehicle"] == "car" and entry["effects"]["ego_body"] is not None:
        roof, hood = car_body(entry["sensor_height"], rng)
        entry["effects"] = entry["effects"] | {"ego_body": roof, "ego_hood": hood}
    if still_share > 0 and rng.random() < still_share:
        entry["params"] = entry["params"] | {"ego_speed": STILL_SPEED}
    return SequenceConfig(**entry, sequence=f"w{stream}_{index:07d}")
