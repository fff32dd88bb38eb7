"""A LiDAR frame's beams, found from its returns alone. A recording keeps only the returns, but the
labeller needs to know where beams went that returned nothing: a ring's elevation tells where a beam
aimed at the ground (a void if nothing came back), and an upward beam with no return in a sector
passed through everything in reach (the sky), which carves a walker's old cells as a return beyond
them would.

Elevations are in the sensor's own (possibly pitched) axes, where a spinning LiDAR's rings lie at
fixed angles."""

from __future__ import annotations

import numpy as np

FINE_BIN = 0.05  # degrees: beam elevations are found to this
ELEVATION_MIN = -90.0  # every beam, a dome's and a pitched LiDAR's steepest too
ELEVATION_MAX = 90.0
SECTORS = 360  # azimuth sectors of the no-return test (1 degree)
DENSE = 0.75  # of a sector: a ring whose returns lie closer has one in every sector it returned from


def sensor_axes(pose: np.ndarray, cloud: np.ndarray) -> np.ndarray:
    """Points (N, 3, odom frame) in the sensor's own frame of the 4x4 sensor -> odom pose."""
    return (cloud - pose[:3, 3]) @ pose[:3, :3]


def elevation_deg(local: np.ndarray) -> np.ndarray:
    return np.degrees(np.arctan2(local[:, 2], np.maximum(np.hypot(local[:, 0], local[:, 1]), 1e-6)))


def _ring_counts(elevation: np.ndarray) -> np.ndarray:
    """Returns per FINE_BIN bin of elevation from ELEVATION_MIN."""
    bins = int((ELEVATION_MAX - ELEVATION_MIN) / FINE_BIN)
    index = np.clip(((elevation - ELEVATION_MIN) / FINE_BIN).astype(np.int64), 0, bins - 1)
    return np.bincount(index, minlength=bins)


def beam_bins(elevation: np.ndarray, counts: np.ndarray | None = None) -> np.ndarray:
    """(bins,) bool over FINE_BIN bins from ELEVATION_MIN: the elevations at which many of the
    frame's returns lie, its rings. Scattered returns (a non-repetitive pattern) make none."""
    counts = _ring_counts(elevation) if counts is None else counts
    return counts >= max(30, 0.001 * len(elevation))


def beam_elevations(elevation: np.ndarray) -> np.ndarray:
    """The centres (degrees) of the frame's rings: runs of neighbouring beam bins, each weighted by
    its returns (a ring's jitter spreads it over a few bins)."""
    counts = _ring_counts(elevation)
    mask = beam_bins(elevation, counts)
    if not mask.any():
        return np.zeros(0)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(np.int8), [0]])))
    centres = ELEVATION_MIN + (np.arange(len(mask)) + 0.5) * FINE_BIN
    weights = counts.astype(np.float64)
    runs = zip(edges[::2], edges[1::2], strict=True)
    return np.array([np.average(centres[a:b], weights=weights[a:b]) for a, b in runs])


def missing_rays(pose: np.ndarray, cloud: np.ndarray, min_elevation: float = 2.0) -> np.ndarray:
    """(M, 3) unit directions (odom axes) of the beams that returned nothing in a frame.

    Each ring whose returns fill its 1-degree sectors densely (consecutive returns at most DENSE
    of a sector apart: a QT64's 0.6 degrees, a VLP-16's 0.2) counts in each sector the frame
    scanned (two rings returned there) where it has no return, if it rises at least
    `min_elevation` degrees in the map's axes. A beam that grazes or meets the ground and returns
    nothing may have met dark asphalt; one rising into the sky met nothing within its range."""
    local = sensor_axes(pose, cloud)
    elevation = elevation_deg(local)
    rings = beam_elevations(elevation)
    if len(rings) < 2:
        return np.zeros((0, 3))
    ring_of = np.abs(elevation[:, None] - rings[None, :]).argmin(axis=1)
    azimuth = np.arctan2(local[:, 1], local[:, 0])
    sector = (np.floor((azimuth + np.pi) / (2 * np.pi) * SECTORS).astype(np.int64)) % SECTORS
    returned = np.zeros((len(rings), SECTORS), bool)
    returned[ring_of, sector] = True
    scanned = returned.sum(axis=0) >= 2
    dense = np.array([_dense(azimuth[ring_of == k]) for k in range(len(rings))])
    missing = ~returned & scanned[None, :] & dense[:, None]
    ring, sec = np.nonzero(missing)
    yaw = -np.pi + (sec + 0.5) * 2 * np.pi / SECTORS
    pitch = np.radians(rings[ring])
    directions = np.stack([np.cos(pitch) * np.cos(yaw), np.cos(pitch) * np.sin(yaw), np.sin(pitch)], 1)
    directions = directions @ pose[:3, :3].T  # the odom frame's axes
    return directions[np.degrees(np.arcsin(np.clip(directions[:, 2], -1, 1))) >= min_elevation]


def _dense(azimuth: np.ndarray) -> bool:
    """Whether a ring's returns lie at most DENSE of a sector apart where it returns (the median gap
    between neighbours): then a sector it has no return in is one its beam found empty, though
    the beam's own jitter moves a return now and then."""
    if len(azimuth) < SECTORS // 4:
        return False
    gaps = np.diff(np.sort(azimuth))
    return float(np.median(gaps)) <= DENSE * 2 * np.pi / SECTORS
