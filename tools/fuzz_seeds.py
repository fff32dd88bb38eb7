#!/usr/bin/env python3
"""Seed inputs for the libFuzzer harnesses (cpp/fuzz/), in their byte formats: every PointCloud2
layout the tests know (Velodyne, Ouster, Livox, uint16 intensity, organised, big-endian, float64)
and pillarizer inputs with ordinary, empty, NaN / Inf and far points.

    build/venv/bin/python tools/fuzz_seeds.py OUT_DIR      # writes OUT_DIR/pointcloud2/*, OUT_DIR/pillarizer/*
"""

from __future__ import annotations

import struct
import sys
from pathlib import Path

import numpy as np

NAMES = ["x", "y", "z", "intensity", "i", "reflectivity", "remission", "ring", "t", ""]  # fuzz_pointcloud2.cpp
CODES = {"i1": 1, "u1": 2, "i2": 3, "u2": 4, "i4": 5, "u4": 6, "f4": 7, "f8": 8}


def cloud(fields: dict[str, tuple[str, int]], step: int, width: int, height: int = 1, big: bool = False) -> bytes:
    """One harness input: the layout header, then width * height points of random values."""
    rng = np.random.default_rng(len(fields) * 131 + step)
    order = ">" if big else "<"
    dtype = np.dtype(
        {
            "names": list(fields),
            "formats": [order + f for f, _ in fields.values()],
            "offsets": [o for _, o in fields.values()],
            "itemsize": step,
        }
    )
    points = np.zeros(width * height, dtype)
    for name, (kind, _) in fields.items():
        points[name] = rng.uniform(-20, 20, len(points)) if kind[0] == "f" else rng.integers(0, 100, len(points))
    header = bytes([len(fields)])
    for name, (kind, offset) in fields.items():
        header += bytes([NAMES.index(name) if name in NAMES else len(NAMES) - 1])
        header += struct.pack("<HBB", offset, CODES[kind], 1)
    header += struct.pack("<HHHIB", height, width, step, step * width, int(big))
    return header + points.tobytes()


def pillar_input(points: np.ndarray, radius=15.0, radial=64, directions=192, frames=1) -> bytes:
    header = struct.pack("<HBHbbB", int(radius * 1000), radial, directions, -30, 30, 0)
    header += bytes([frames - 1]) + bytes([0, 0, 0] * frames) + bytes([40])  # poses, model height 0.8 m
    return header + points.astype("<f4").tobytes()


def main(out: Path) -> None:
    xyz = {"x": ("f4", 0), "y": ("f4", 4), "z": ("f4", 8)}
    clouds = {
        "velodyne": cloud({**xyz, "intensity": ("f4", 16), "ring": ("u2", 20), "t": ("f4", 24)}, 32, 50),
        "ouster": cloud(
            {**xyz, "intensity": ("f4", 16), "t": ("u4", 20), "reflectivity": ("u2", 24), "ring": ("u2", 26)}, 48, 40
        ),  # fmt: skip
        "livox": cloud({**xyz, "intensity": ("f4", 12), "t": ("f8", 18)}, 26, 30),
        "uint16_intensity": cloud({**xyz, "intensity": ("u2", 12)}, 16, 30),
        "organised": cloud({**xyz, "intensity": ("f4", 12)}, 16, 8, height=4),
        "big_endian": cloud({**xyz, "intensity": ("f4", 12)}, 16, 20, big=True),
        "float64": cloud({"x": ("f8", 0), "y": ("f8", 8), "z": ("f8", 16), "intensity": ("f8", 24)}, 32, 20),
        "no_intensity": cloud(xyz, 12, 20),
    }
    rng = np.random.default_rng(0)
    ordinary = np.column_stack([rng.uniform(-20, 20, (400, 2)), rng.uniform(-2, 1, 400), rng.random(400)])
    odd = ordinary[:40].copy()
    odd[::3, 0], odd[1::3, 2], odd[2::5, 3] = np.nan, np.inf, -np.inf
    pillars = {
        "ordinary": pillar_input(ordinary),
        "three_frames": pillar_input(ordinary, frames=3),
        "nan_inf": pillar_input(odd),
        "far_and_near": pillar_input(np.array([[1e30, 0, 0, 0], [0.0, 0, 0, 0], [14.999, 0, 0, 1], [-1e-30, 0, 0, 0]])),
        "empty": pillar_input(np.zeros((0, 4))),
        "paper_grid": pillar_input(ordinary, radial=128, directions=384),
    }
    for kind, seeds in (("pointcloud2", clouds), ("pillarizer", pillars)):
        (out / kind).mkdir(parents=True, exist_ok=True)
        for name, data in seeds.items():
            (out / kind / name).write_bytes(data)
    print(f"wrote {len(clouds)} + {len(pillars)} seeds to {out}")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(Path(sys.argv[1]))
