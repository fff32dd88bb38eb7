"""Property tests (hypothesis) of the Python wrappers around the native core and of the label
readers: for any input, the right answer (against numpy) or a ValueError with a reason, never
another exception, a crash or a silent wrong size."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from cad_layer import GridSpec, pillar_stats, pillarize, pointcloud2_to_array
from cad_train.data.labels import CATEGORY_NAMES, parse_categories, parse_depths, read_depths, write_depths
from reference.native import reference_pillar_stats, reference_pillarize
from tests.test_pointcloud2 import DATATYPE, expected_rows, rosbags_message

SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])

# -- PointCloud2 -------------------------------------------------------------------------------
FORMATS = ["f4", "f8", "u1", "i1", "u2", "i2", "u4", "i4"]


@st.composite
def layouts(draw):
    """A structured dtype like a driver's: x, y, z, maybe an intensity, extra fields, any order,
    padding, either byte order."""
    names = ["x", "y", "z", *draw(st.sets(st.sampled_from(["ring", "t", "ambient"]), max_size=3))]
    intensity = draw(st.sampled_from([None, "intensity", "i", "reflectivity", "remission"]))
    names += [intensity] if intensity else []
    names = draw(st.permutations(names))
    formats = [draw(st.sampled_from(FORMATS[:2] if n in "xyz" else FORMATS)) for n in names]
    order = draw(st.sampled_from("<>"))
    offsets, at = [], 0
    for fmt in formats:
        at += draw(st.integers(0, 3))  # padding, unaligned too (Livox packs a float64 at 18)
        offsets.append(at)
        at += np.dtype(fmt).itemsize
    itemsize = at + draw(st.integers(0, 8))
    return np.dtype({"names": names, "formats": [order + f for f in formats], "offsets": offsets,
                     "itemsize": itemsize})  # fmt: skip


@SETTINGS
@given(dtype=layouts(), height=st.integers(1, 3), width=st.integers(0, 12), padding=st.integers(0, 9),
       seed=st.integers(0, 2**32 - 1))  # fmt: skip
def test_any_driver_layout_decodes_like_numpy(dtype, height, width, padding, seed):
    rng = np.random.default_rng(seed)
    points = np.zeros(height * width, dtype=dtype)
    for name in dtype.names:
        kind = dtype[name]
        if kind.kind == "f":
            values = rng.uniform(-80, 80, len(points))
            values[rng.uniform(size=len(points)) < 0.1] = rng.choice([np.nan, np.inf, -np.inf])
        else:
            info = np.iinfo(kind)
            values = rng.integers(info.min, info.max, len(points), endpoint=True)
        points[name] = values
    msg = rosbags_message(points, height=height, row_padding=padding)
    msg.is_bigendian = dtype["x"].byteorder == ">"  # the helper reads it from the first field, maybe a byte
    got = pointcloud2_to_array(msg)
    assert got.shape == (height * width, 4) and got.dtype == np.float32
    np.testing.assert_array_equal(got, expected_rows(points))


field = st.tuples(
    st.sampled_from(["x", "y", "z", "intensity", "ring", "", "x"]),
    st.integers(-4, 40),  # offset
    st.integers(-1, 10),  # datatype, some unknown
    st.integers(-1, 3),  # count
)


class Message:
    def __init__(self, **kw):
        self.__dict__.update(kw)


class Field:
    def __init__(self, name, offset, datatype, count):
        self.name, self.offset, self.datatype, self.count = name, offset, datatype, count


@SETTINGS
@given(fields=st.lists(field, max_size=6), height=st.integers(-1, 4), width=st.integers(-1, 9),
       point_step=st.integers(-1, 40), row_step=st.integers(-1, 400), big=st.booleans(),
       data=st.binary(max_size=600))  # fmt: skip
def test_any_malformed_cloud_gives_the_rows_or_a_value_error(fields, height, width, point_step, row_step, big, data):
    msg = Message(fields=[Field(*f) for f in fields], height=height, width=width, point_step=point_step,
                  row_step=row_step, is_bigendian=big, data=data)  # fmt: skip
    try:
        got = pointcloud2_to_array(msg)
    except ValueError as error:
        assert str(error)  # a reason
        return
    assert got.shape == (height * width, 4) and got.dtype == np.float32
    if height * width:  # an empty cloud may have no fields (default-constructed messages do)
        assert {"x", "y", "z"} <= {name for name, _, datatype, _ in fields if datatype in DATATYPE.values()}


# -- the pillarizer ------------------------------------------------------------------------------
coordinate = st.one_of(
    st.floats(-40, 40, width=32),
    # Built as float32, so each is exactly representable: hypothesis refuses a value the array's dtype rounds.
    st.sampled_from([float(np.float32(v)) for v in (0.0, -0.0, np.nan, np.inf, -np.inf, 1e30, -1e30, 14.999999, 15.0)]),
)


@st.composite
def clouds(draw, max_points=60):
    n = draw(st.integers(0, max_points))
    return draw(arrays(np.float32, (n, 4), elements=coordinate))


grids = st.builds(
    GridSpec,
    radius=st.floats(1.0, 30.0),
    num_radial=st.integers(1, 40),
    num_directions=st.integers(4, 400),
    z_min=st.floats(-5.0, -0.1),
    z_max=st.floats(0.1, 5.0),
    min_radius=st.floats(0.0, 0.9),
)


def yaw_pose(yaw: float, x: float, y: float) -> np.ndarray:
    pose = np.eye(4)
    pose[:2, :2] = [[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]]
    pose[:2, 3] = x, y
    return pose


poses = st.builds(yaw_pose, st.floats(-np.pi, np.pi), st.floats(-5, 5), st.floats(-5, 5))


@SETTINGS
@given(frames=st.lists(clouds(), min_size=1, max_size=3), grid=grids, data=st.data())
def test_pillarize_keeps_exactly_the_points_numpy_keeps(frames, grid, data):
    frame_poses = [np.eye(4)] + [data.draw(poses) for _ in frames[1:]]
    result = pillarize(frames, frame_poses, grid)
    features, index, counts = reference_pillarize(frames, frame_poses, grid)
    np.testing.assert_array_equal(result.frame_counts, counts)
    np.testing.assert_array_equal(result.features[:, :5], features[:, :5])
    # The same pillar, except for a point exactly on a direction edge (x = 0 after a pose, say), which
    # float64 rounding of the edge (cos(-pi/2) is 6e-17) may put on either side (docs/pillarizer.md).
    differ = result.pillar_index != index
    if differ.any():
        x, y = features[differ, 0].astype(np.float64), features[differ, 1].astype(np.float64)
        position = (np.arctan2(y, x) + np.pi) / (2 * np.pi / grid.num_directions)
        assert (np.abs(position - np.round(position)) < 1e-9).all(), "a point off the edges in another pillar"
        step = (result.pillar_index[differ] - index[differ]) % grid.num_directions
        assert np.isin(step, [1, grid.num_directions - 1]).all()
    same = ~differ  # the centre offsets are from the pillar's centre
    np.testing.assert_allclose(result.features[same, 5:], features[same, 5:], rtol=0, atol=1e-5)
    assert np.isfinite(result.features).all()
    stats = pillar_stats(frames, frame_poses, grid)
    if not differ.any():  # (an edge point moves its statistics with it)
        np.testing.assert_allclose(stats, reference_pillar_stats(frames, frame_poses, grid), rtol=1e-4, atol=1e-4)
    assert np.isfinite(stats).all()


bad_frame = st.one_of(
    arrays(st.sampled_from([np.float64, np.int32, np.float16]), st.tuples(st.integers(0, 5), st.just(4))),
    arrays(np.float32, st.tuples(st.integers(0, 5), st.integers(0, 6).filter(lambda c: c != 4))),
    arrays(np.float32, st.tuples(st.integers(0, 5))),
    st.lists(st.floats(), max_size=8),
    st.none(),
)


@SETTINGS
@given(frame=bad_frame)
def test_a_frame_of_the_wrong_dtype_or_shape_is_refused_with_the_reason(frame):
    grid = GridSpec(radius=15.0, num_radial=8, num_directions=16)
    with pytest.raises(ValueError, match="frame 0: points must"):
        pillarize([frame], [np.eye(4)], grid)


@SETTINGS
@given(frames=st.lists(clouds(5), min_size=1, max_size=3), count=st.integers(0, 4),
       bad=st.sampled_from(["nan", "shape", "scale"]))  # fmt: skip
def test_poses_that_are_not_rigid_or_do_not_match_are_refused(frames, count, bad):
    grid = GridSpec(radius=15.0, num_radial=8, num_directions=16)
    frame_poses = [np.eye(4) for _ in range(count)]
    if count == len(frames):  # the right number: break one
        broken = np.eye(4)
        broken[0, 0] = {"nan": np.nan, "scale": 2.0, "shape": 1.0}[bad]
        frame_poses[-1] = broken[:3] if bad == "shape" else broken
    with pytest.raises(ValueError):
        pillarize(frames, frame_poses, grid)


# -- label files -------------------------------------------------------------------------------
@SETTINGS
@given(raw=st.binary(max_size=200), expected=st.one_of(st.none(), st.integers(0, 30)))
def test_any_bytes_parse_as_valid_depths_or_fail_with_the_file_named(raw, expected):
    try:
        depths = parse_depths(raw, expected, where="x.data")
    except ValueError as error:
        assert str(error).startswith("x.data: ")
        return
    assert depths.dtype == np.float64 and len(depths) * 8 == len(raw)
    assert np.isfinite(depths).all() and (depths >= 0).all()
    assert expected is None or len(depths) == expected
    np.testing.assert_array_equal(depths, np.frombuffer(raw, "<f8"))


@SETTINGS
@given(raw=st.binary(max_size=100), expected=st.one_of(st.none(), st.integers(0, 30)))
def test_any_bytes_parse_as_valid_categories_or_fail_with_the_file_named(raw, expected):
    try:
        codes = parse_categories(raw, expected, where="x.cat")
    except ValueError as error:
        assert str(error).startswith("x.cat: ")
        return
    assert codes.dtype == np.uint8 and len(codes) == len(raw) and (codes < len(CATEGORY_NAMES)).all()
    assert expected is None or len(codes) == expected


@SETTINGS
@given(depths=arrays(np.float64, st.integers(0, 40), elements=st.floats(0, 1e6)))
def test_written_depths_read_back_exactly(tmp_path_factory, depths):
    path = tmp_path_factory.mktemp("labels") / "000000.data"
    write_depths(path, depths)
    np.testing.assert_array_equal(read_depths(path, len(depths)), depths)
