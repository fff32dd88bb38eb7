"""The native pillarizer against the numpy reference, hand-made clouds and bad input."""

import math
import platform
import shutil
import subprocess

import numpy as np
import pytest
import torch

from cad_layer import FEATURE_NAMES, STAT_NAMES, GridSpec, pillar_stats, pillarize
from reference.native import lidar_like_cloud, random_rigid_pose, reference_pillar_stats, reference_pillarize

PAPER_GRID = GridSpec()  # R 15 m, 128 x 384
SMALL_GRID = GridSpec(radius=8.0, num_radial=32, num_directions=90, z_min=-2.0, z_max=1.5, min_radius=0.5)


def assert_matches_reference(frames, poses, grid):
    result = pillarize(frames, poses, grid)
    features, index, counts = reference_pillarize(frames, poses, grid)
    np.testing.assert_array_equal(result.frame_counts, counts)
    np.testing.assert_array_equal(result.pillar_index, index)
    # Positions, intensity and range are the same float32 operations on both sides: bit-exact.
    np.testing.assert_array_equal(result.features[:, :5], features[:, :5])
    # Pillar-centre offsets use float64 tables natively and np.cos/np.sin here: equal to float32 rounding.
    np.testing.assert_allclose(result.features[:, 5:], features[:, 5:], rtol=0, atol=1e-6)
    assert result.features.dtype == np.float32 and result.pillar_index.dtype == np.int64
    return result


@pytest.mark.parametrize("grid", [PAPER_GRID, SMALL_GRID], ids=["paper", "small"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_multiframe_clouds_match_reference(grid, seed):
    rng = np.random.default_rng(seed)
    frames = [lidar_like_cloud(rng, int(rng.integers(2000, 6000))) for _ in range(5)]
    poses = [random_rigid_pose(rng) for _ in range(5)]
    result = assert_matches_reference(frames, poses, grid)
    assert result.num_frames == 5 and result.frame_counts.min() > 0


def test_one_point_inside_every_pillar_lands_in_that_pillar():
    g, rng = PAPER_GRID, np.random.default_rng(7)
    i, j = (a.ravel() for a in np.meshgrid(np.arange(g.num_radial), np.arange(g.num_directions), indexing="ij"))
    # Stay a hair inside each cell so float32 coordinates cannot round across its border.
    r = (i + rng.uniform(0.01, 0.99, i.size)) * g.radial_step
    phi = -np.pi + (j + rng.uniform(0.01, 0.99, j.size)) * g.direction_step
    frame = np.column_stack(
        [r * np.cos(phi), r * np.sin(phi), rng.uniform(-2.9, 2.9, r.size), rng.random(r.size)]
    ).astype(np.float32)
    result = assert_matches_reference([frame], [np.eye(4)], g)
    np.testing.assert_array_equal(result.pillar_index, i * g.num_directions + j)


def pillar_centre(grid, i, j, z=0.0, intensity=1.0):
    r = (i + 0.5) * grid.radial_step
    phi = -math.pi + (j + 0.5) * grid.direction_step
    return [r * math.cos(phi), r * math.sin(phi), z, intensity]


def test_points_at_pillar_centres_land_in_their_pillar_with_zero_offsets():
    cells = [(0, 0), (0, 383), (127, 0), (127, 383), (64, 192), (10, 95), (99, 288)]
    frame = np.array([pillar_centre(PAPER_GRID, i, j) for i, j in cells], dtype=np.float32)
    result = pillarize([frame], [np.eye(4)], PAPER_GRID)
    np.testing.assert_array_equal(result.pillar_index, [i * 384 + j for i, j in cells])
    offsets = result.features[:, [FEATURE_NAMES.index(n) for n in ("dx", "dy", "dr")]]
    np.testing.assert_allclose(offsets, 0.0, atol=1e-5)


def test_direction_convention_forward_left_back_right():
    # Ray j is centred at -pi + (j + 0.5) * 2pi / N: x forward is between rays N/2 - 1 and N/2,
    # so probe just either side of each axis.
    eps = 1e-3
    frame = np.array(
        [[5, -eps, 0, 0], [5, eps, 0, 0], [eps, 5, 0, 0], [-5, eps, 0, 0], [-5, -eps, 0, 0], [eps, -5, 0, 0]],
        dtype=np.float32,
    )
    j = pillarize([frame], [np.eye(4)], PAPER_GRID).pillar_index % 384
    np.testing.assert_array_equal(j, [191, 192, 287, 383, 0, 96])


def test_history_frame_is_moved_into_the_current_frame():
    # The robot drove 2 m forward: a point 6 m ahead in the old frame is 4 m ahead now.
    old_pose, current_pose = np.eye(4), np.eye(4)
    current_pose[0, 3] = 2.0
    point = np.array(pillar_centre(PAPER_GRID, 50, 200), dtype=np.float32)[None]
    moved = point.copy()
    moved[0, 0] += 2.0
    result = pillarize([point, moved], [current_pose, old_pose], PAPER_GRID)
    np.testing.assert_array_equal(result.frame_counts, [1, 1])
    np.testing.assert_allclose(result.features[1, :3], result.features[0, :3], atol=1e-5)
    assert result.pillar_index[1] == result.pillar_index[0] + 128 * 384


def test_crop_drops_points_outside_the_cylinder_and_non_finite_points():
    g = SMALL_GRID
    frame = np.array(
        [
            [1.0, 0.0, 0.0, 1.0],  # kept
            [0.3, 0.0, 0.0, 1.0],  # inside min_radius
            [8.0, 0.0, 0.0, 1.0],  # r == radius is outside [min_radius, radius)
            [7.99, 0.0, 0.0, 1.0],  # kept, last radial bin
            [1.0, 0.0, -2.0, 1.0],  # z == z_min is inside
            [1.0, 0.0, 1.5, 1.0],  # z == z_max is outside
            [np.nan, 0.0, 0.0, 1.0],
            [1.0, np.inf, 0.0, 1.0],
            [1.0, 0.0, 0.0, np.nan],  # non-finite intensity: dropped, not propagated into features
        ],
        dtype=np.float32,
    )
    result = pillarize([frame], [np.eye(4)], g)
    np.testing.assert_allclose(result.features[:, 0], [1.0, 7.99, 1.0], rtol=1e-6)
    assert result.pillar_index[1] // g.num_directions == g.num_radial - 1
    assert np.isfinite(result.features).all()


def test_empty_frames_and_frames_emptied_by_the_crop():
    far = np.array([[100.0, 0, 0, 0]], dtype=np.float32)
    result = pillarize([np.zeros((0, 4), np.float32), far, np.zeros((0, 4), np.float32)], [np.eye(4)] * 3, PAPER_GRID)
    assert result.features.shape == (0, len(FEATURE_NAMES)) and result.pillar_index.shape == (0,)
    np.testing.assert_array_equal(result.frame_counts, [0, 0, 0])


def test_scatter_amax_builds_polar_features_of_the_paper_shape():
    rng = np.random.default_rng(3)
    frames = [lidar_like_cloud(rng, 3000) for _ in range(3)]
    result = pillarize(frames, [random_rigid_pose(rng, 0.5) for _ in range(3)], SMALL_GRID)
    feats = torch.from_numpy(result.features)
    index = torch.from_numpy(result.pillar_index)
    dense = torch.full((result.num_pillars, feats.shape[1]), -torch.inf)
    dense.scatter_reduce_(0, index[:, None].expand_as(feats), feats, reduce="amax")
    f_p = dense.view(3, SMALL_GRID.num_radial, SMALL_GRID.num_directions, -1).permute(0, 3, 1, 2)
    assert f_p.shape == (3, len(FEATURE_NAMES), 32, 90)
    # Each frame's points fill only that frame's slice, and every pillar holds its own maximum.
    frame_of_point = np.repeat(np.arange(3), result.frame_counts)
    np.testing.assert_array_equal(result.pillar_index // (32 * 90), frame_of_point)
    k, rest = divmod(int(result.pillar_index[0]), 32 * 90)
    in_pillar = result.pillar_index == result.pillar_index[0]
    np.testing.assert_allclose(f_p[k, :, rest // 90, rest % 90].numpy(), result.features[in_pillar].max(axis=0))


GOOD = np.zeros((3, 4), np.float32)


@pytest.mark.parametrize(
    ("frames", "poses", "message"),
    [
        ([], [], "at least one frame"),
        ([GOOD.astype(np.float64)], [np.eye(4)], "float32"),
        ([GOOD[:, :3]], [np.eye(4)], r"shape \(N, 4\)"),
        ([GOOD[None]], [np.eye(4)], r"shape \(N, 4\)"),
        ([GOOD.tolist()], [np.eye(4)], "numpy array"),
        (GOOD, [np.eye(4)], "sequence"),
        ([GOOD, GOOD], [np.eye(4)], "2 frames but 1 poses"),
        ([GOOD], [np.eye(3)], "4x4"),
        ([GOOD], [np.full((4, 4), np.nan)], "not finite"),
        ([GOOD], [np.ones((4, 4))], "homogeneous"),
        ([GOOD], [np.diag([0.0, 0.0, 0.0, 1.0])], "not rigid"),
        ([GOOD], [np.diag([2.0, 2.0, 2.0, 1.0])], "not rigid"),
        ([GOOD], [np.diag([1.0, 1.0, -1.0, 1.0])], "not rigid"),
        ([GOOD], [np.array([["a"] * 4] * 4)], "pose must be a 4x4 float array"),
    ],
)
def test_bad_input_raises_value_error_naming_the_problem(frames, poses, message):
    with pytest.raises(ValueError, match=message):
        pillarize(frames, poses, PAPER_GRID)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"radius": 0.0}, "radius"),
        ({"radius": math.inf}, "radius"),
        ({"num_radial": 0}, "num_radial"),
        ({"num_radial": 2.5}, "integer"),
        ({"num_directions": 2}, "num_directions"),
        ({"num_directions": 100_000}, "num_directions"),
        ({"z_min": 1.0, "z_max": 1.0}, "z_min"),
        ({"min_radius": 20.0}, "min_radius"),
    ],
)
def test_bad_grid_raises_value_error(kwargs, message):
    with pytest.raises(ValueError, match=message):
        GridSpec(**kwargs)


def test_non_contiguous_input_is_accepted():
    rng = np.random.default_rng(5)
    wide = np.asfortranarray(lidar_like_cloud(rng, 1000))
    assert_matches_reference([wide], [np.eye(4)], PAPER_GRID)


def test_direction_angles_follow_the_laserscan_convention():
    angles = PAPER_GRID.direction_angles()
    assert angles[0] == pytest.approx(-math.pi + math.pi / 384)
    np.testing.assert_allclose(np.diff(angles), 2 * math.pi / 384)


@pytest.mark.parametrize("seed", [0, 1])
def test_model_frame_moves_every_frame_into_the_ground_frame(seed):
    from cad_layer.ground import Mount

    rng = np.random.default_rng(seed)
    frames = [lidar_like_cloud(rng, 4000) for _ in range(3)]
    poses = [random_rigid_pose(rng) for _ in range(3)]
    model_frame = Mount(1.4, roll_deg=3.0, pitch_deg=-4.0).model_frame()
    result = pillarize(frames, poses, SMALL_GRID, model_frame)
    features, index, counts = reference_pillarize(frames, poses, SMALL_GRID, model_frame)
    # float64 products in another order natively: a point on a bin edge may fall either way.
    assert abs(len(index) - len(result.pillar_index)) <= 3
    same = result.pillar_index[: len(index)] == index[: len(result.pillar_index)]
    assert same.mean() > 0.999
    n = min(len(index), len(result.pillar_index))
    np.testing.assert_allclose(result.features[:n][same[:n], :5], features[:n][same[:n], :5], atol=1e-4)
    np.testing.assert_array_equal(np.abs(result.frame_counts - counts) <= 3, True)


def test_ground_frame_puts_the_ground_at_zero_whatever_the_mount_height():
    from cad_layer.ground import Mount

    ring = np.array([[5.0 * math.cos(a), 5.0 * math.sin(a), 0.0, 0.1] for a in np.linspace(-3, 3, 50)], np.float32)
    for height in (0.3, 0.8, 1.73, 2.2):
        cloud = ring.copy()
        cloud[:, 2] = -height  # the road, seen from a LiDAR `height` m above it
        result = pillarize([cloud], [np.eye(4)], SMALL_GRID, Mount(height).model_frame())
        np.testing.assert_allclose(result.features[:, 2], 0.0, atol=1e-6)
        np.testing.assert_allclose(result.features[:, 4], 5.0, atol=1e-5)  # ranges from the LiDAR's axis


def test_model_frame_must_be_rigid():
    cloud = np.zeros((1, 4), np.float32)
    with pytest.raises(ValueError, match="model frame is not rigid"):
        pillarize([cloud], [np.eye(4)], SMALL_GRID, np.diag([2.0, 1.0, 1.0, 1.0]))
    with pytest.raises(ValueError, match="model_frame must be a 4x4"):
        pillarize([cloud], [np.eye(4)], SMALL_GRID, np.eye(3))


# Per-pillar statistics (pillar_stats): the same points, reduced per pillar.
STATS_GRID = GridSpec(radius=15.0, num_radial=32, num_directions=96, z_min=-3.0, z_max=3.0, min_radius=0.0)


def test_pillar_stats_match_the_numpy_reference_over_frames_and_a_tilted_mount():
    rng = np.random.default_rng(3)
    frames = [lidar_like_cloud(rng, 5000) for _ in range(3)]
    frames[1][::50, 2] = np.nan  # dropped, as by pillarize
    poses = [np.eye(4)] + [random_rigid_pose(rng, 1.0) for _ in range(2)]
    from cad_layer.ground import Mount

    model_frame = Mount(1.2, roll_deg=2.0, pitch_deg=-3.0).model_frame()
    stats = pillar_stats(frames, poses, STATS_GRID, model_frame)
    assert stats.shape == (3, 32, 96, len(STAT_NAMES)) and stats.dtype == np.float32
    expected = reference_pillar_stats(frames, poses, STATS_GRID, model_frame)
    np.testing.assert_allclose(stats, expected, atol=2e-5)
    occupied = stats[..., STAT_NAMES.index("log_count")] > 0
    assert occupied.mean() > 0.2 and not stats[~occupied].any()  # empty pillars are all zero


def test_pillar_stats_of_known_points():
    # Three points in one pillar at z 0.1, 0.2, 0.6 and intensity 3, 6, 9: the statistics by hand.
    r, phi = 10.5 * 15.0 / 32, -np.pi + 10.5 * 2 * np.pi / 96  # the centre of pillar (10, 10)
    cloud = np.array([[r * np.cos(phi), r * np.sin(phi), z, i] for z, i in [(0.1, 3), (0.2, 6), (0.6, 9)]], np.float32)
    stats = pillar_stats([cloud], [np.eye(4)], STATS_GRID)[0, 10, 10]
    z = np.array([0.1, 0.2, 0.6])
    expected = [np.log(4.0), 0.6, 0.1, z.mean(), z.std(), 0.0, 6.0]
    np.testing.assert_allclose(stats, expected, atol=2e-5)
    assert np.count_nonzero(pillar_stats([cloud], [np.eye(4)], STATS_GRID)[..., 0]) == 1


def test_pillar_stats_reject_bad_input_like_pillarize():
    with pytest.raises(ValueError, match="float32"):
        pillar_stats([np.zeros((3, 4))], [np.eye(4)], STATS_GRID)
    with pytest.raises(ValueError, match="frames but"):
        pillar_stats([np.zeros((3, 4), np.float32)], [], STATS_GRID)
    with pytest.raises(ValueError, match="not rigid"):
        pillar_stats([np.zeros((3, 4), np.float32)], [np.diag([2.0, 1, 1, 1])], STATS_GRID)
    empty = pillar_stats([np.zeros((0, 4), np.float32)] * 2, [np.eye(4)] * 2, STATS_GRID)
    assert empty.shape == (2, 32, 96, len(STAT_NAMES)) and not empty.any()


def test_planar_statistics_are_the_channels_last_ones_with_the_statistics_in_front():
    """layout "planar" (what the half-stem network reads without a transpose) holds the same
    values, bit for bit, with the statistics axis moved in front of the grid."""
    rng = np.random.default_rng(4)
    frames = [lidar_like_cloud(rng, 4000) for _ in range(5)]
    poses = [np.eye(4)] + [random_rigid_pose(rng, 1.0) for _ in range(4)]
    planar = pillar_stats(frames, poses, STATS_GRID, layout="planar")
    assert planar.shape == (5, len(STAT_NAMES), 32, 96) and planar.flags.c_contiguous
    np.testing.assert_array_equal(planar, pillar_stats(frames, poses, STATS_GRID).transpose(0, 3, 1, 2))
    with pytest.raises(ValueError, match="layout must be one of"):
        pillar_stats(frames, poses, STATS_GRID, layout="nhwc")


@pytest.mark.skipif(platform.machine() != "x86_64" or shutil.which("objdump") is None, reason="x86-64 with objdump")
def test_the_native_point_kernel_is_vectorised_on_avx2():
    """The per-point pass must be vectorised in the AVX2 clone the loader picks on AVX2 CPUs. GCC
    12 left it scalar over one logical not (docs/cpu_realtime.md); the statistics then took about
    twice as long. The built module holds AVX2 code (ymm registers) only where the compiler
    vectorised a loop."""
    from cad_layer import _native

    listing = subprocess.run(["objdump", "-d", "--no-show-raw-insn", _native.__file__], capture_output=True,
                             text=True, check=True).stdout  # fmt: skip
    assert listing.count("%ymm") > 100
