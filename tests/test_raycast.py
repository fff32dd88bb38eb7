"""The native ray caster against analytic answers: ground planes and steps, voids, boxes, cylinders."""

import math

import numpy as np
import pytest

from cad_train.sim.raycast import cast_rays, height_field

NO_BOXES, NO_CYLINDERS = np.zeros((0, 8)), np.zeros((0, 6))
GROUND, OBJECT, ABSORBED = 1, 2, 3


def flat_field(height=0.0, size=40.0, resolution=0.05):
    n = int(size / resolution)
    surface = np.full((n, n), height, np.float32)
    return surface, np.full((n, n), -np.inf, np.float32), -size / 2


def cast(
    surface,
    void_floor,
    x0,
    boxes=NO_BOXES,
    cylinders=NO_CYLINDERS,
    origin=(0, 0, 1.0),
    dirs=((1, 0, 0),),
    max_range=100.0,
    resolution=0.05,
):
    field = height_field(x0, x0, resolution, surface, void_floor)
    d = np.asarray(dirs, np.float64)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return cast_rays(
        field,
        np.asarray(boxes, np.float64).reshape(-1, 8),
        np.asarray(cylinders, np.float64).reshape(-1, 6),
        np.broadcast_to(np.asarray(origin, np.float64), d.shape),
        d,
        max_range,
    )


@pytest.mark.parametrize("elevation", [-0.05, -0.3, -1.2])
def test_downward_rays_hit_the_ground_plane(elevation):
    r, cos_i, oid, kind = cast(*flat_field(0.0), dirs=[(math.cos(elevation), 0.3, math.sin(elevation))])
    d = np.array([math.cos(elevation), 0.3, math.sin(elevation)])
    expected = 1.0 / (-d[2] / np.linalg.norm(d))
    assert kind[0] == GROUND and oid[0] == 0
    assert r[0] == pytest.approx(expected, rel=1e-9)
    assert cos_i[0] == pytest.approx(-d[2] / np.linalg.norm(d), rel=1e-6)


def test_rays_that_leave_the_world_or_exceed_max_range_return_nothing():
    r, _, _, kind = cast(*flat_field(0.0), dirs=[(1, 0, 0), (0, 1, 0.2), (1, 0, -0.01)], max_range=50.0)
    np.testing.assert_array_equal(kind, [0, 0, 0])  # horizontal, upward, and ground at 100 m > max range
    assert np.isinf(r).all()


def test_a_curb_face_is_hit_on_its_side():
    surface, void_floor, x0 = flat_field(0.0)
    surface[:, int((6.0 - x0) / 0.05) :] = 0.15  # a 15 cm step up at x = 6 m
    r, cos_i, _, kind = cast(surface, void_floor, x0, origin=(0, 0, 0.1), dirs=[(1, 0, 0)])
    assert kind[0] == GROUND and r[0] == pytest.approx(6.0, abs=1e-9) and cos_i[0] == pytest.approx(1.0)


def test_water_absorbs_and_a_bottomless_drop_returns_nothing_until_its_far_wall():
    surface, void_floor, x0 = flat_field(0.0)
    col = lambda x: int((x - x0) / 0.05)  # noqa: E731
    surface[:, col(5.0) : col(15.0)] = np.nan
    void_floor[:, col(5.0) : col(15.0)] = -1.0
    d = (math.cos(-0.2), 0, math.sin(-0.2))  # reaches z = 0 at 4.93 m: still on the ground
    d2 = (math.cos(-0.15), 0, math.sin(-0.15))  # over the water, absorbed at z = -1
    r, _, _, kind = cast(surface, void_floor, x0, dirs=[d, d2])
    assert kind[0] == GROUND
    assert kind[1] == ABSORBED and r[1] == pytest.approx(2.0 / math.sin(0.15), rel=1e-9)
    void_floor[:, col(5.0) : col(15.0)] = -np.inf  # a cliff: the ray hits the far wall of the gap
    r, _, _, kind = cast(surface, void_floor, x0, dirs=[d2])
    assert kind[0] == GROUND and r[0] * math.cos(0.15) == pytest.approx(15.0, abs=1e-9)


@pytest.mark.parametrize("yaw", [0.0, 0.4, math.pi / 2, -2.0])
def test_yawed_box_face_distance(yaw):
    # A box whose near face is 7 m ahead, whatever its yaw: hx along its own x faces the sensor.
    c, s = math.cos(yaw), math.sin(yaw)
    face_normal = np.array([-c, -s])
    centre = 7.5 * np.array([c, s])
    box = [centre[0], centre[1], yaw, 0.5, 2.0, 0.0, 2.0, 42]
    r, cos_i, oid, kind = cast(*flat_field(0.0), boxes=[box], dirs=[(c, s, 0)])
    assert kind[0] == OBJECT and oid[0] == 42 and r[0] == pytest.approx(7.0, abs=1e-9)
    assert cos_i[0] == pytest.approx(abs(face_normal @ [c, s]), abs=1e-6)


def test_cylinder_side_top_and_a_ray_passing_over_it():
    cyl = [5.0, 0.0, 0.5, 0.0, 1.5, 7]
    d_top = (4.8, 0, 1.5 - 2.5)  # from (0, 0, 2.5) down onto the top cap near its centre
    r, _, oid, kind = cast(*flat_field(0.0), cylinders=[cyl], origin=(0, 0, 1.0), dirs=[(1, 0, 0), (1, 0.0999, 0)])
    assert kind[0] == OBJECT and oid[0] == 7 and r[0] == pytest.approx(4.5, abs=1e-9)
    y = 0.0999 / math.hypot(1, 0.0999)
    assert r[1] == pytest.approx(5.0 * math.sqrt(1 - y**2) - math.sqrt(0.25 - 25 * y**2), abs=1e-9)
    r, _, _, kind = cast(*flat_field(0.0), cylinders=[cyl], origin=(0, 0, 2.5), dirs=[d_top, (1, 0, 0)])
    assert kind[0] == OBJECT and r[0] == pytest.approx(np.linalg.norm(d_top), abs=1e-9)
    assert kind[1] == 0  # horizontal at 2.5 m passes over the 1.5 m cylinder


def test_nearest_of_many_objects_wins_in_every_direction():
    rng = np.random.default_rng(0)
    cylinders = np.column_stack(
        [rng.uniform(-15, 15, (60, 2)), rng.uniform(0.1, 0.5, 60), np.zeros(60), np.full(60, 3.0), np.arange(1, 61)]
    )
    cylinders = cylinders[np.hypot(cylinders[:, 0], cylinders[:, 1]) > cylinders[:, 2] + 0.1]
    angles = np.linspace(-np.pi, np.pi, 720, endpoint=False)
    dirs = np.column_stack([np.cos(angles), np.sin(angles), np.zeros_like(angles)])
    r, _, oid, kind = cast(*flat_field(0.0), cylinders=cylinders, dirs=dirs, origin=(0, 0, 1.0))
    # Brute force in numpy: every ray against every circle.
    cx, cy, rad = cylinders[:, 0], cylinders[:, 1], cylinders[:, 2]
    b = dirs[:, :1] * cx + dirs[:, 1:2] * cy
    disc = b**2 - (cx**2 + cy**2 - rad**2)
    t = np.where(disc >= 0, b - np.sqrt(np.maximum(disc, 0)), np.inf)
    t = np.where(t > 0, t, np.inf)
    best = t.min(axis=1)
    hit = np.isfinite(best) & (best < 20 * math.sqrt(2))
    np.testing.assert_allclose(r[hit], best[hit], atol=1e-9)
    np.testing.assert_array_equal(oid[hit], cylinders[t.argmin(axis=1)[hit], 5].astype(np.uint32))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"dirs": [(2.0, 0, 0)], "normalise": False}, "unit"),
        ({"boxes": [[0, 0, 0, -1, 1, 0, 1, 1]]}, "box"),
        ({"cylinders": [[0, 0, 0.5, 2, 1, 1]]}, "cylinder"),
        ({"origin": (np.nan, 0, 1)}, "not finite"),
        ({"max_range": 0.0}, "max_range"),
    ],
)
def test_bad_input_raises_value_error(kwargs, message):
    surface, void_floor, x0 = flat_field(0.0, size=4)
    field = height_field(x0, x0, 0.05, surface, void_floor)
    dirs = np.asarray(kwargs.get("dirs", [(1, 0, 0)]), np.float64)
    with pytest.raises(ValueError, match=message):
        cast_rays(
            field,
            np.asarray(kwargs.get("boxes", NO_BOXES), np.float64).reshape(-1, 8),
            np.asarray(kwargs.get("cylinders", NO_CYLINDERS), np.float64).reshape(-1, 6),
            np.asarray([kwargs.get("origin", (0, 0, 1))], np.float64),
            dirs,
            kwargs.get("max_range", 10.0),
        )


def test_bad_height_fields_raise_value_error():
    ok = np.zeros((4, 4), np.float32)
    with pytest.raises(ValueError, match="one shape"):
        height_field(0, 0, 0.1, ok, np.zeros((4, 5), np.float32))
    with pytest.raises(ValueError, match="finite or NaN"):
        height_field(0, 0, 0.1, np.full((4, 4), np.inf, np.float32), ok)
    with pytest.raises(ValueError, match="resolution"):
        height_field(0, 0, 0.0, ok, ok)


def test_street_primitives_agree_with_a_numpy_brute_force():
    from cad_train.common.profiles import CAR
    from cad_train.sim.ground import Ground
    from cad_train.sim.scenarios import build_world
    from cad_train.sim.sensors import SENSORS
    from reference.native import brute_force_cast

    world = build_world("street", seed=0, ego_on="road")
    flat = Ground.flat(*world.ground.extent).native()
    pose, prims = world.ego_pose(1.0, CAR.sensor_height), world.primitives_at(1.0)
    dirs = (SENSORS["hdl64"].directions() @ pose[:3, :3].T)[::13]
    native = cast_rays(flat, prims.boxes, prims.cylinders, np.broadcast_to(pose[:3, 3], dirs.shape), dirs, 120.0)[0]
    reference = brute_force_cast(prims.boxes, prims.cylinders, pose[:3, 3], dirs, 0.0, world.ground.extent, 120.0)
    np.testing.assert_array_equal(np.isfinite(native), np.isfinite(reference))
    hit = np.isfinite(native)
    np.testing.assert_allclose(native[hit], reference[hit], atol=1e-9)
