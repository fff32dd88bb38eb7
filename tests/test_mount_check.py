"""The mount check: the ground's plane in a mount's frame, from analytic clouds, and a warning only
for a mount that stays off."""

import logging
import math

import numpy as np
import pytest

from cad_layer.ground import Mount
from cad_layer.model import SHIPPED_MODEL, CADModel
from cad_layer.mount_check import GroundFit, MountWatch, fit_ground
from cad_layer.runtime import CADRuntime


def street(height: float, rise_x_deg: float = 0.0, rise_y_deg: float = 0.0, seed: int = 0) -> np.ndarray:
    """A sensor-frame cloud: ground `height` below the LiDAR rising by the given angles, with 15% of
    the points on objects 0.3-1.5 m above it and a few NaN rows."""
    rng = np.random.default_rng(seed)
    r, a = np.sqrt(rng.uniform(1.0, 400.0, 30_000)), rng.uniform(-math.pi, math.pi, 30_000)
    x, y = r * np.cos(a), r * np.sin(a)
    z = -height + math.tan(math.radians(rise_x_deg)) * x + math.tan(math.radians(rise_y_deg)) * y
    z = z + np.where(rng.random(len(z)) < 0.15, rng.uniform(0.3, 1.5, len(z)), rng.normal(0, 0.01, len(z)))
    cloud = np.column_stack([x, y, z, np.zeros_like(x)]).astype(np.float32)
    cloud[::1000] = np.nan
    return cloud


def test_the_fit_reads_a_tilted_ground_and_a_wrong_height():
    fit = fit_ground(street(1.9, rise_x_deg=1.0, rise_y_deg=-2.5), Mount(2.1))  # recorded 0.2 m too high, level
    assert fit.slope_x_deg == pytest.approx(1.0, abs=0.05) and fit.slope_y_deg == pytest.approx(-2.5, abs=0.05)
    assert fit.height_m == pytest.approx(0.2, abs=0.01) and fit.is_off()
    assert fit.tilt_deg == pytest.approx(math.hypot(1.0, 2.5), abs=0.05)
    level = fit.levelled(Mount(2.1))  # the mount the fit suggests puts the same ground level at 0
    again = fit_ground(street(1.9, rise_x_deg=1.0, rise_y_deg=-2.5), level)
    assert again.tilt_deg < 0.1 and abs(again.height_m) < 0.01 and not again.is_off()


def test_a_right_mount_is_not_off_and_too_little_ground_gives_no_fit():
    assert not fit_ground(street(0.8), Mount(0.8)).is_off()
    assert fit_ground(np.zeros((0, 4), np.float32), Mount(0.8)) is None
    assert fit_ground(np.full((100, 4), np.nan, np.float32), Mount(0.8)) is None
    wall = np.column_stack([np.full(5000, 4.0), np.linspace(-2, 2, 5000), np.linspace(-0.5, 2, 5000), np.zeros(5000)])
    assert fit_ground(wall.astype(np.float32), Mount(0.8)) is None  # nothing 3-15 m out on the ground


def test_the_watch_warns_once_for_a_mount_that_stays_off(caplog):
    watch = MountWatch(every=2, window=3)
    with caplog.at_level(logging.WARNING, logger="cad_layer.mount_check"):
        for k in range(12):
            watch.check("velodyne", street(1.7, rise_y_deg=2.4, seed=k), Mount(1.73))
            watch.check("os1", street(0.8, seed=k), Mount(0.8))
    warnings = [r.getMessage() for r in caplog.records]
    assert len(warnings) == 1 and "mount of velodyne looks off" in warnings[0] and "+2.4 deg to the left" in warnings[0]
    assert "levelled it would be height 1.70 m, roll -2.4 deg, pitch +0.0 deg" in warnings[0]


def test_one_tilted_cloud_among_level_ones_is_no_warning(caplog):
    watch = MountWatch(every=1, window=5)
    with caplog.at_level(logging.WARNING, logger="cad_layer.mount_check"):
        for k in range(10):
            watch.check("velodyne", street(0.8, rise_x_deg=6.0 if k == 4 else 0.0, seed=k), Mount(0.8))  # a ramp
    assert not caplog.records
    median = watch.check("velodyne", street(0.8, seed=99), Mount(0.8))
    assert isinstance(median, GroundFit) and median.tilt_deg < 0.2


def test_the_runtime_checks_the_mount_of_the_clouds_it_is_given(caplog):
    runtime = CADRuntime(CADModel.load(SHIPPED_MODEL), mount=Mount(1.73))
    runtime.mount_watch = MountWatch(every=1, window=2)
    with caplog.at_level(logging.WARNING, logger="cad_layer.mount_check"):
        for k in range(3):
            runtime.push(0.1 * k, street(1.73, rise_y_deg=3.0, seed=k), np.eye(4), frame="velodyne")
    assert any("mount of velodyne looks off" in r.getMessage() for r in caplog.records)
