"""Sensor, mount and scene randomisation per sequence (benchmark v2).

A model that has seen one LiDAR at one height only works there. Each randomised sequence draws,
from its own seed, a sensor (unless given), a platform (robot or car) with its mount height,
tilt and body, the driver's artefacts (intensity scale, noise, dropouts, mixed pixels, sweep motion)
and the scene's parameters. The drawn values become an explicit SequenceConfig, so they are written
into the saved benchmark.yaml and every sequence's meta.json.
"""

from __future__ import annotations

import numpy as np

from cad_train.sim.lidar import SensorEffects
from cad_train.sim.sensors import CAR_SENSORS, SENSORS

ROBOT_SENSORS = ("vlp16", "vlp32c", "os0-32", "os0-64", "os0-128", "os1-32", "os1-64", "os1-128", "pandar-xt32",
                 "livox-mid360", "hdl32e", "os1-32-gradient")  # fmt: skip
HEIGHTS = {"robot": (0.3, 1.2), "car": (1.5, 2.2)}
MAX_TILT_DEG = 5.0


INDOOR = ("indoor_corridor", "stair_hall", "loading_dock")  # robots only


def _platform(scenario: str, sensor: str | None, rng: np.random.Generator) -> tuple[str, str]:
    if sensor is None:
        platform = "car" if scenario not in INDOOR and rng.random() < 0.5 else "robot"
        pool = CAR_SENSORS if platform == "car" else ROBOT_SENSORS
        return platform, str(rng.choice(pool))
    if sensor not in SENSORS:
        raise ValueError(f"unknown sensor {sensor!r}; known: {', '.join(SENSORS)}")
    if scenario in INDOOR or sensor not in CAR_SENSORS:
        return "robot", sensor
    if sensor in ROBOT_SENSORS:
        return ("car" if rng.random() < 0.5 else "robot"), sensor
    return "car", sensor


def _effects(platform: str, sensor: str, rng: np.random.Generator) -> SensorEffects:
    intensity = "reflectivity" if sensor.startswith("os") else str(rng.choice(["unit", "unit", "byte", "none"]))
    body = None
    if rng.random() < 0.7:  # many drivers do not crop the robot's own returns
        # Centred on the LiDAR (left = right); wider, off-centre bodies were tried: docs/real_sensors.md.
        if platform == "car":  # hood, trunk and sides seen from a roof rack
            front, back, half_width, top = (rng.uniform(1.8, 2.8), rng.uniform(1.8, 2.8), rng.uniform(0.8, 1.0),
                                            rng.uniform(0.35, 0.9))  # fmt: skip
        else:  # a robot's deck or frame below its LiDAR
            front, back, half_width, top = (rng.uniform(0.2, 0.5), rng.uniform(0.2, 0.6), rng.uniform(0.2, 0.4),
                                            rng.uniform(0.05, 0.3))  # fmt: skip
        body = (front, back, half_width, half_width, top)
    return SensorEffects(
        intensity=intensity,
        range_noise_scale=float(rng.uniform(0.5, 2.0)),
        dark_dropout=float(rng.uniform(0.0, 0.6)),
        mixed_pixels=float(rng.uniform(0.0, 0.4)),
        sweep_motion=bool(rng.random() < 0.7),
        ego_body=None if body is None else tuple(round(float(v), 3) for v in body),
    )


def scene_params(scenario: str, platform: str, rng: np.random.Generator) -> dict:
    """Scene parameters that follow the platform: cars drive on wide roads, robots anywhere."""
    if scenario != "street":
        return {}
    params = {
        "road_half_width": float(rng.uniform(3.5, 8.0)),
        "sidewalk_width": float(rng.uniform(2.5, 6.0)),
        "curb_height": (0.1, 0.2),
        "parked_cars": int(rng.integers(4, 20)),
        "pedestrians": int(rng.integers(2, 14)),
        "clear_ego_track": True,
    }
    if platform == "car":  # some drive beside the curb (no parked cars there), some beside parked cars
        offset = float(rng.uniform(1.3, 2.5) if rng.random() < 0.5 else rng.uniform(3.7, 5.0))
        params |= {"ego_on": "road", "ego_speed": float(rng.uniform(3.0, 10.0)), "moving_cars": int(rng.integers(1, 6)),
                   "ego_lane_offset": round(offset, 2)}  # fmt: skip
    elif rng.random() < 0.5:
        params |= {"ego_on": "road", "ego_speed": float(rng.uniform(1.0, 2.5))}
    return params


def randomised(entry: dict) -> dict:
    """The entry (`randomise: true`, scenario, seed, frames, ...) with every drawn value filled in."""
    entry = {k: v for k, v in entry.items() if k != "randomise"}
    rng = np.random.default_rng([entry.get("seed", 0), 7])
    platform, sensor = _platform(entry["scenario"], entry.get("sensor"), rng)
    low, high = HEIGHTS[platform]
    tilt = rng.uniform(-MAX_TILT_DEG, MAX_TILT_DEG, 2) * (rng.random() < 0.6)
    drawn = {
        "sensor": sensor,
        "vehicle": "car" if platform == "car" else "ugv",
        "sensor_height": round(float(rng.uniform(low, high)), 3),
        "mount_tilt_deg": tuple(round(float(a), 2) for a in tilt),
        "height_error": round(float(rng.normal(0.0, 0.05)), 3),  # a tape measure, not a survey
        "ego_tilt_deg": round(float(rng.uniform(0.2, 1.5)), 2),
        "effects": _effects(platform, sensor, rng).model_dump(),
        "params": scene_params(entry["scenario"], platform, rng) | entry.get("params", {}),
    }
    return drawn | {k: v for k, v in entry.items() if k != "params"}
