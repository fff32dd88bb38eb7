"""Plain-numpy statement of the pillarizer's contract, kept independent of the native code.

Straightforward float64 maths with np.arctan2 for the direction; the tests require the native
pillarizer to give the same points, the same pillar indices and the same features.
"""

from __future__ import annotations

import numpy as np


def rigid_transform(current: np.ndarray, history: np.ndarray) -> np.ndarray:
    """inv(current) @ history for rigid poses, in float64 with one fixed order of operations, as float32."""
    c, h = np.asarray(current, dtype=np.float64), np.asarray(history, dtype=np.float64)
    inv = np.zeros((3, 4))
    inv[:, :3] = c[:3, :3].T
    for r in range(3):
        inv[r, 3] = -(c[0, r] * c[0, 3] + c[1, r] * c[1, 3] + c[2, r] * c[2, 3])
    t = np.zeros((3, 4))
    for r in range(3):
        for col in range(4):
            t[r, col] = inv[r, 0] * h[0, col] + inv[r, 1] * h[1, col] + inv[r, 2] * h[2, col]
            if col == 3:
                t[r, col] = t[r, col] + inv[r, 3]
    return t.astype(np.float32)


def reference_pillarize(frames, poses, grid, model_frame=None):
    """Returns (features (M, 8) float32, pillar_index (M,) int64, frame_counts (f+1,) int64).

    Positions, range and the crop are float32 (the feature precision); the direction (arctan2) and
    the pillar-centre offsets are float64. `model_frame` (current sensor -> model frame) moves frame
    k by model_frame @ inv(pose_0) @ pose_k.
    """
    f32 = np.float32
    dr = grid.radius / grid.num_radial
    dphi = 2.0 * np.pi / grid.num_directions
    features, indices, counts = [], [], []
    for k, (frame, pose) in enumerate(zip(frames, poses, strict=True)):
        if model_frame is None:
            t = np.eye(4, dtype=f32)[:3] if k == 0 else rigid_transform(poses[0], pose)
        else:
            t = (np.asarray(model_frame) @ np.linalg.inv(poses[0]) @ pose)[:3].astype(f32)
        p = frame[np.isfinite(frame).all(axis=1)]
        with np.errstate(over="ignore", invalid="ignore"):  # huge coordinates overflow to inf: cropped
            x, y, z = (t[r, 0] * p[:, 0] + t[r, 1] * p[:, 1] + t[r, 2] * p[:, 2] + t[r, 3] for r in range(3))
            r = np.sqrt(x * x + y * y)
        keep = (z >= f32(grid.z_min)) & (z < f32(grid.z_max)) & (r >= f32(grid.min_radius)) & (r < f32(grid.radius))
        x, y, z, r, intensity = x[keep], y[keep], z[keep], r[keep], p[keep, 3]
        i = np.minimum(np.floor(r / f32(dr)).astype(np.int64), grid.num_radial - 1)
        x64, y64 = x.astype(np.float64), y.astype(np.float64)
        j = np.floor((np.arctan2(y64, x64) + np.pi) / dphi).astype(np.int64) % grid.num_directions
        j = np.where(r == 0, grid.num_directions // 2, j)  # on the axis: the bin of angle 0, by definition
        r_centre = (i + 0.5) * dr
        phi_centre = -np.pi + (j + 0.5) * dphi
        offsets = [x64 - r_centre * np.cos(phi_centre), y64 - r_centre * np.sin(phi_centre), r - r_centre]
        features.append(np.column_stack([x, y, z, intensity, r, *(o.astype(f32) for o in offsets)]))
        indices.append((k * grid.num_radial + i) * grid.num_directions + j)
        counts.append(len(i))
    return np.concatenate(features), np.concatenate(indices), np.asarray(counts, dtype=np.int64)


def random_rigid_pose(rng: np.random.Generator, max_translation: float = 3.0) -> np.ndarray:
    """A random sensor -> odom pose: yaw-dominated rotation plus small roll/pitch, as a UGV drives."""
    yaw, pitch, roll = rng.uniform(-np.pi, np.pi), rng.normal(0, 0.05), rng.normal(0, 0.05)
    cz, sz, cy, sy, cx, sx = np.cos(yaw), np.sin(yaw), np.cos(pitch), np.sin(pitch), np.cos(roll), np.sin(roll)
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    pose = np.eye(4)
    pose[:3, :3] = rz @ ry @ rx
    pose[:3, 3] = [*rng.uniform(-max_translation, max_translation, 2), rng.normal(0, 0.1)]
    return pose


def lidar_like_cloud(rng: np.random.Generator, n: int, max_range: float = 40.0) -> np.ndarray:
    """Points spread like a spinning LiDAR's: dense near, sparse far, ground plus vertical structure."""
    azimuth = rng.uniform(-np.pi, np.pi, n)
    r = max_range * rng.power(0.6, n)
    z = np.where(rng.random(n) < 0.6, rng.normal(-1.7, 0.05, n), rng.uniform(-2.0, 2.5, n))
    intensity = rng.random(n)
    return np.stack([r * np.cos(azimuth), r * np.sin(azimuth), z, intensity], axis=1).astype(np.float32)


def brute_force_cast(boxes, cylinders, origin, dirs, ground_z, extent, max_range):
    """Brute force: every ray against every primitive and the plane z = ground_z inside `extent`."""
    best = np.full(len(dirs), np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_ground = (ground_z - origin[2]) / dirs[:, 2]
    gx, gy = origin[0] + t_ground * dirs[:, 0], origin[1] + t_ground * dirs[:, 1]
    inside = (gx >= extent[0]) & (gx < extent[2]) & (gy >= extent[1]) & (gy < extent[3])
    best = np.where((t_ground > 0) & inside, t_ground, best)
    o = origin[None, :]
    for b in boxes:
        c, s = np.cos(b[2]), np.sin(b[2])
        lo = np.array(
            [c * (o[0, 0] - b[0]) + s * (o[0, 1] - b[1]), -s * (o[0, 0] - b[0]) + c * (o[0, 1] - b[1]), o[0, 2]]
        )
        ld = np.column_stack([c * dirs[:, 0] + s * dirs[:, 1], -s * dirs[:, 0] + c * dirs[:, 1], dirs[:, 2]])
        lower, upper = np.array([-b[3], -b[4], b[5]]), np.array([b[3], b[4], b[6]])
        with np.errstate(divide="ignore", invalid="ignore"):
            a, z = (lower - lo) / ld, (upper - lo) / ld
        t_in = np.nanmax(np.minimum(a, z), axis=1)
        t_out = np.nanmin(np.maximum(a, z), axis=1)
        hit = (t_in <= t_out) & (t_in >= 0)
        best = np.where(hit & (t_in < best), t_in, best)
    for cx, cy, r, z0, z1, _ in cylinders:
        px, py = origin[0] - cx, origin[1] - cy
        a = dirs[:, 0] ** 2 + dirs[:, 1] ** 2
        b = px * dirs[:, 0] + py * dirs[:, 1]
        disc = b * b - a * (px * px + py * py - r * r)
        with np.errstate(invalid="ignore", divide="ignore"):
            t = (-b - np.sqrt(disc)) / a
        z = origin[2] + t * dirs[:, 2]
        side = (disc >= 0) & (t >= 0) & (z >= z0) & (z <= z1)
        best = np.where(side & (t < best), t, best)
        for cap_z, seen_from in ((z1, origin[2] > z1), (z0, origin[2] < z0)):  # top from above, bottom from below
            with np.errstate(divide="ignore", invalid="ignore"):
                t_cap = (cap_z - origin[2]) / dirs[:, 2]
            qx, qy = px + t_cap * dirs[:, 0], py + t_cap * dirs[:, 1]
            cap = seen_from & (t_cap >= 0) & (qx * qx + qy * qy <= r * r)
            best = np.where(cap & (t_cap < best), t_cap, best)
    return np.where(best <= max_range, best, np.inf)


def reference_pillar_stats(frames, poses, grid, model_frame=None) -> np.ndarray:
    """Per-pillar statistics (cad_layer.STAT_NAMES) of reference_pillarize's points, in float64:
    (f+1, N_r, N_phi, 7), empty pillars 0."""
    features, index, _ = reference_pillarize(frames, poses, grid, model_frame)
    per_frame = grid.num_radial * grid.num_directions
    pillars = len(frames) * per_frame
    z = features[:, 2].astype(np.float64)
    dr = features[:, 7].astype(np.float64) / (grid.radius / grid.num_radial)
    count = np.bincount(index, minlength=pillars).astype(np.float64)
    occupied = count > 0
    n = np.maximum(count, 1)
    mean = np.bincount(index, z, pillars) / n
    z_max = np.full(pillars, -np.inf)
    z_min = np.full(pillars, np.inf)
    np.maximum.at(z_max, index, z)
    np.minimum.at(z_min, index, z)
    spread = np.sqrt(np.maximum(np.bincount(index, (z - mean[index]) ** 2, pillars) / n, 0.0))
    stats = [
        np.log1p(count),
        z_max,
        z_min,
        mean,
        spread,
        np.bincount(index, dr, pillars) / n,
        np.bincount(index, features[:, 3].astype(np.float64), pillars) / n,
    ]
    out = np.stack([np.where(occupied, s, 0.0) for s in stats])  # (7, pillars)
    return out.reshape(7, len(frames), grid.num_radial, grid.num_directions).transpose(1, 2, 3, 0)
