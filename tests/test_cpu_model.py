"""The CPU-first model: per-pillar statistics (native vs numpy), the network, its export and the
inference backends (TorchScript, ONNX Runtime, OpenVINO) agreeing with the eager network."""

import importlib.util

import numpy as np
import pytest
import torch

from cad_layer import STAT_NAMES, GridSpec, pillar_stats
from cad_layer.backends import BACKENDS
from cad_layer.decode import decode, depth_to_class
from cad_layer.ground import Mount
from cad_layer.model import ONNX_FILE, CADModel
from cad_train.data.kitti import find_sequences
from cad_train.data.samples import CADDataset, mirrored_and_turned, relabel, thinned
from cad_train.data.selection import select
from cad_train.training.export import export, load_checkpoint
from cad_train.training.fit import fit
from cad_train.training.model import CADNetCPU, build_model
from cad_train.training.model.cpu_net import PlanarInput, RayContext, rays_of_blocks
from cad_train.training.model.fusion import StabilityAttention
from reference.native import lidar_like_cloud, random_rigid_pose
from tests.tiny import tiny_config, tiny_dataset

GRID = GridSpec(radius=15.0, num_radial=32, num_directions=96, z_min=-3.0, z_max=3.0, min_radius=0.0)
CPU_MODEL = {
    "arch": "cpu",
    "pillar_channels": 8,
    "unet_channels": 8,
    "embed_channels": 4,
    "use_intensity": False,
    "deep_channels": [8, 16, 16],
    "ray_context": True,
}
INSTALLED = [name for name in BACKENDS if name == "torchscript" or importlib.util.find_spec(name) is not None]


def test_sam_mixes_keys_as_the_papers_correlation_vector_would():
    """w_k = sigmoid(b + sum_m a_m (Q_k . K_n_m) / sqrt(E)) over the frames n_m != k: a loop reference."""
    torch.manual_seed(0)
    sam = StabilityAttention(6, 4, 3).eval()
    f_p = torch.randn(2, 4, 6, 8, 12)
    _, weights = sam(f_p)
    small = torch.nn.functional.max_pool2d(f_p.reshape(8, 6, 8, 12), 2)
    keys, queries = sam.key(small).reshape(2, 4, 4, 4, 6), sam.query(small).reshape(2, 4, 4, 4, 6)
    a, b = sam.weight.weight[0], sam.weight.bias[0]
    for k in range(1, 4):
        others = [n for n in range(4) if n != k]
        logit = b + sum(a[m] * (queries[:, k] * keys[:, n]).sum(1) / 2.0 for m, n in enumerate(others))
        expected = torch.sigmoid(logit).repeat_interleave(2, -2).repeat_interleave(2, -1)
        torch.testing.assert_close(weights[:, k - 1, 0], expected, rtol=1e-5, atol=1e-6)


def test_the_cpu_network_keeps_the_direction_axis_circular():
    """Rolling the input along directions rolls the output the same way (no seam at -pi)."""
    cfg = tiny_config(model=CPU_MODEL, grid={"num_radial": 32, "num_directions": 96, "radius": 15.0})
    torch.manual_seed(0)
    net = build_model(cfg.grid, cfg.model).eval()
    assert isinstance(net, CADNetCPU)
    stats = torch.rand(1, 3, 32, 96, len(STAT_NAMES))
    with torch.no_grad():
        out, rolled = net(stats), net(torch.roll(stats, 16, dims=3))
    assert out.shape == (1, 96, 32)
    torch.testing.assert_close(torch.roll(out, 16, dims=1), rolled, rtol=1e-4, atol=1e-5)


def test_ray_context_sees_only_what_lies_nearer_the_sensor_along_the_same_ray():
    """Changing a cell changes the context of that cell and of the cells farther out on its ray,
    and of nothing nearer the sensor nor on other rays."""
    torch.manual_seed(0)
    context = RayContext(4).eval()
    x = torch.rand(1, 4, 16, 12)
    changed = x.clone()
    changed[0, :, 6, 5] += 3.0
    with torch.no_grad():
        moved = (context(changed) - context(x)).abs().sum(1)[0]
    assert moved[:6].max() == 0 and moved[:, :5].max() == 0 and moved[:, 6:].max() == 0
    assert (moved[6:, 5] > 0).all()


def test_deep_stages_that_do_not_divide_the_grid_are_refused():
    cfg = tiny_config(model={**CPU_MODEL, "deep_channels": [8, 8, 8, 8]}, grid={"num_radial": 32, "num_directions": 80})
    with pytest.raises(ValueError, match="divisible by 32"):
        build_model(cfg.grid, cfg.model)
    cfg = tiny_config(model={**CPU_MODEL, "deep_channels": [8, 8], "deep_blocks": [1]})
    with pytest.raises(ValueError, match="deep_blocks has 1 entries"):
        build_model(cfg.grid, cfg.model)
    with pytest.raises(ValueError, match="ray_context: options of arch 'cpu', not of 'paper'"):
        tiny_config(model={"ray_context": True})


def tiny_run(tmp_path_factory, name: str, model: dict):
    """(dataset root, best checkpoint, exported file) of a tiny fit of `model`."""
    root = tmp_path_factory.mktemp(f"tiny_{name}")
    tiny_dataset(root, frames=8, sequence="00")
    out = tmp_path_factory.mktemp(f"{name}_run")
    train, val = select([root], [])
    best = fit(tiny_config(model=model), train, val, out)
    return root, best, export(best, out / "model.pt")


@pytest.fixture(scope="module")
def cpu_run(tmp_path_factory):
    return tiny_run(tmp_path_factory, "cpu", CPU_MODEL)


@pytest.mark.parametrize("backend", INSTALLED)
def test_every_backend_gives_the_eager_networks_depths(cpu_run, backend):
    root, best, path = cpu_run
    net, cfg, _ = load_checkpoint(best)
    model = CADModel.load(path, backend=backend)
    assert model.input_kind == "pillar_stats" and model.backend_name.startswith(backend)
    seq = find_sequences(root)[0]
    frames, poses = [seq.scan(i) for i in (4, 3, 2)], [seq.poses[i] for i in (4, 3, 2)]
    stats = pillar_stats(frames, poses, cfg.grid, seq.model_frame)
    with torch.no_grad():
        logits = net(torch.from_numpy(stats[None]))
    expected_depth, _ = decode(logits, cfg.grid)
    depth, confidence = model.infer(frames, poses, seq.mount)
    if model.backend_name in BACKENDS:  # float32: the same classes
        np.testing.assert_allclose(depth, expected_depth[0].numpy(), atol=1e-6)
    else:
        # Reduced precision (OpenVINO's bf16) may only swap classes that were nearly tied: the class
        # it picks has, under the float32 network, a probability within 0.05 of the best one.
        probabilities = torch.softmax(logits[0], dim=-1).numpy()
        picked = depth_to_class(torch.from_numpy(depth), cfg.grid).numpy()
        chosen = probabilities[np.arange(len(picked)), picked]
        assert np.all(chosen >= probabilities.max(axis=1) - 0.05)
    assert np.all((confidence > 0) & (confidence <= 1))


def test_auto_picks_an_installed_backend_and_says_why(cpu_run):
    _, _, path = cpu_run
    model = CADModel.load(path)
    assert model.backend_name.split("-")[0] in INSTALLED
    if len(INSTALLED) > 1:
        assert set(model.backend_timings) >= {"torchscript"} and min(model.backend_timings.values()) > 0
    with pytest.raises(ValueError, match="backend must be"):
        CADModel.load(path, backend="tensorrt")


def test_the_model_file_carries_onnx_only_for_statistics_models(cpu_run):
    _, _, path = cpu_run
    extra = {ONNX_FILE: ""}
    torch.jit.load(str(path), _extra_files=extra)
    assert len(extra[ONNX_FILE]) > 1000


def test_a_corrupt_onnx_falls_back_to_torchscript_with_the_reason(cpu_run, tmp_path, caplog):
    _, _, path = cpu_run
    extra = {"cad_model.json": "", ONNX_FILE: ""}
    module = torch.jit.load(str(path), _extra_files=extra)
    bad = tmp_path / "bad_onnx.pt"
    torch.jit.save(module, str(bad), _extra_files={"cad_model.json": extra["cad_model.json"], ONNX_FILE: b"junk"})
    model = CADModel.load(bad)
    assert model.backend_name == "torchscript"
    if len(INSTALLED) > 1:
        assert "refused the model's ONNX" in caplog.text
        with pytest.raises(ValueError, match="refused the model's ONNX"):
            CADModel.load(bad, backend=INSTALLED[1])
    with pytest.raises(ValueError, match="runs on TorchScript only|carries no ONNX"):
        torch.jit.save(module, str(tmp_path / "no_onnx.pt"), _extra_files={"cad_model.json": extra["cad_model.json"]})
        CADModel.load(tmp_path / "no_onnx.pt", backend="onnxruntime")


def test_cad_eval_scores_in_float32_whichever_backend_is_fastest_here(cpu_run, tmp_path):
    from cad_train.methods.registry import CADMethod

    _, _, path = cpu_run
    expected = "onnxruntime" if "onnxruntime" in INSTALLED else "torchscript"
    assert CADMethod(path).model.backend_name == expected  # not OpenVINO's bf16, not a timing race
    extra = {"cad_model.json": "", ONNX_FILE: ""}
    module = torch.jit.load(str(path), _extra_files=extra)
    torch.jit.save(module, str(tmp_path / "no_onnx.pt"), _extra_files={"cad_model.json": extra["cad_model.json"]})
    assert CADMethod(tmp_path / "no_onnx.pt").model.backend_name == "torchscript"


def test_a_mirrored_and_turned_sample_is_the_same_scene_with_its_labels_moved():
    """Augmentation is exact: the statistics of the mirrored, turned points are the statistics of
    the original flipped and rolled along directions, as the labels are."""
    rng = np.random.default_rng(5)
    frames = [lidar_like_cloud(rng, 4000) for _ in range(2)]
    poses = [np.eye(4), random_rigid_pose(rng, 0.5)]
    model_frame = Mount(1.0, roll_deg=2.0, pitch_deg=-1.0).model_frame()
    stats = pillar_stats(frames, poses, GRID, model_frame)
    for mirror, shift in [(True, 0), (False, 7), (True, 30)]:
        moved = mirrored_and_turned(frames, poses, model_frame, mirror, shift, GRID)
        augmented = pillar_stats(moved[0], moved[1], GRID, moved[2])
        expected = np.roll(stats[:, :, ::-1] if mirror else stats, shift, axis=2)
        # points within float rounding of a bin edge may change bins: nearly every pillar agrees
        same = np.all(np.abs(augmented - expected) < 1e-3, axis=-1)
        assert same.mean() > 0.995
        labels = np.arange(96.0)
        assert relabel(labels, mirror, shift)[shift % 96] == (95.0 if mirror else 0.0)


def test_an_augmented_training_sample_moves_its_statistics_and_labels_together(cpu_run):
    root, best, _ = cpu_run
    _, cfg, _ = load_checkpoint(best)
    refs, _ = select([root], [])
    plain = CADDataset(refs, cfg.grid, cfg.model.num_history, "pillar_stats")[3]
    augmented_set = CADDataset(refs, cfg.grid, cfg.model.num_history, "pillar_stats", augment=True)
    torch.manual_seed(1)
    mirror, shift = bool(torch.randint(2, ()).item()), int(torch.randint(cfg.grid.num_directions, ()).item())
    torch.manual_seed(1)
    augmented = augmented_set[3]
    assert mirror or shift
    stats = plain["stats"].numpy()
    expected = np.roll(stats[:, :, ::-1] if mirror else stats, shift, axis=2)
    np.testing.assert_array_equal(augmented["stats"].numpy(), expected)
    np.testing.assert_array_equal(augmented["depths"].numpy(), relabel(plain["depths"].numpy(), mirror, shift))
    np.testing.assert_array_equal(augmented["labels"].numpy(), relabel(plain["labels"].numpy(), mirror, shift))


def test_thinning_keeps_a_random_subset_of_each_frame_in_order():
    rng = np.random.default_rng(0)
    frames = [rng.normal(size=(20000, 4)).astype(np.float32), rng.normal(size=(5000, 4)).astype(np.float32)]
    assert all(np.array_equal(a, b) for a, b in zip(thinned(frames, 0.0), frames, strict=True))
    torch.manual_seed(0)
    kept = thinned(frames, 0.4)
    for frame, subset in zip(frames, kept, strict=True):
        assert 0.57 < len(subset) / len(frame) < 0.63
        rows = {row.tobytes(): k for k, row in enumerate(frame)}
        order = [rows[row.tobytes()] for row in subset]  # every kept point is one of the frame's
        assert order == sorted(order)


def test_a_thinned_training_sample_has_fewer_points_and_the_same_labels(cpu_run):
    root, best, _ = cpu_run
    _, cfg, _ = load_checkpoint(best)
    refs, _ = select([root], [])
    plain = CADDataset(refs, cfg.grid, cfg.model.num_history, "pillar_stats")[3]
    torch.manual_seed(2)
    thin = CADDataset(refs, cfg.grid, cfg.model.num_history, "pillar_stats", thin_points=0.9)[3]
    count = STAT_NAMES.index("log_count")
    points = [np.expm1(s["stats"][..., count].numpy()).sum() for s in (plain, thin)]
    assert points[1] < points[0]
    np.testing.assert_array_equal(thin["labels"].numpy(), plain["labels"].numpy())
    np.testing.assert_array_equal(thin["depths"].numpy(), plain["depths"].numpy())


HALF_MODEL = {**CPU_MODEL, "stem": "half"}


def test_the_half_stem_keeps_directions_circular_and_reads_planar_statistics_alike():
    """The half stem: rolling the input rolls the output; its planar entry (what its file runs)
    gives what the channels-last forward (what training runs) gives; each 2 x 2 block of pillars
    gets back 4 logits of its own."""
    cfg = tiny_config(model=HALF_MODEL, grid={"num_radial": 32, "num_directions": 96, "radius": 15.0})
    torch.manual_seed(0)
    net = build_model(cfg.grid, cfg.model).eval()
    stats = torch.rand(1, 3, 32, 96, len(STAT_NAMES))
    with torch.no_grad():
        out, rolled = net(stats), net(torch.roll(stats, 16, dims=3))
        planar = PlanarInput(net)(stats.permute(0, 1, 4, 2, 3).contiguous())
    assert out.shape == (1, 96, 32)
    torch.testing.assert_close(torch.roll(out, 16, dims=1), rolled, rtol=1e-4, atol=1e-5)
    torch.testing.assert_close(planar, out, rtol=1e-5, atol=1e-6)
    with torch.no_grad():  # the head's 4 channels land on the 4 pillars of their cell
        head = torch.arange(4.0).reshape(1, 4, 1, 1).expand(1, 4, 16, 48)
        pillars = rays_of_blocks(head)[0]  # (N_phi, N_r): channel = 2 * radial offset + direction offset
    assert pillars[0, 0] == 0 and pillars[1, 0] == 1 and pillars[0, 1] == 2 and pillars[1, 1] == 3
    with pytest.raises(ValueError, match="stem 'half'"):
        PlanarInput(build_model(cfg.grid, tiny_config(model=CPU_MODEL).model))
    with pytest.raises(ValueError, match="stem: options of arch 'cpu'"):
        tiny_config(model={"stem": "half"})


def test_the_sam_history_sum_is_the_weighted_sum_over_history_frames():
    """F_h = sum_k F_p^k W_k, written as explicit adds (faster in ONNX Runtime): against einsum."""
    torch.manual_seed(1)
    sam = StabilityAttention(6, 4, 3, fuse_kernel=1).eval()
    f_p = torch.randn(2, 4, 6, 8, 12)
    with torch.no_grad():
        fused, weights = sam(f_p)
        expected = sam.fuse(torch.cat([f_p[:, 0], torch.einsum("bkchw,bkhw->bchw", f_p[:, 1:], weights[:, :, 0])], 1))
    torch.testing.assert_close(fused, expected, rtol=1e-5, atol=1e-6)


@pytest.fixture(scope="module")
def half_run(tmp_path_factory):
    return tiny_run(tmp_path_factory, "half", HALF_MODEL)


@pytest.mark.parametrize("backend", INSTALLED)
def test_a_half_stem_file_reads_planar_statistics_on_every_backend(half_run, backend):
    """Exported, the half stem says it reads planar statistics; the runtime asks the native core
    for them and every backend gives the eager network's depths."""
    root, best, path = half_run
    net, cfg, _ = load_checkpoint(best)
    model = CADModel.load(path, backend=backend)
    g = cfg.grid
    assert model.meta.stats_layout == "planar"
    assert model.stats_shape == (3, len(STAT_NAMES), g.num_radial, g.num_directions)
    seq = find_sequences(root)[0]
    frames, poses = [seq.scan(i) for i in (4, 3, 2)], [seq.poses[i] for i in (4, 3, 2)]
    stats = pillar_stats(frames, poses, cfg.grid, seq.model_frame)  # channels last, as training reads
    with torch.no_grad():
        expected_depth, _ = decode(net(torch.from_numpy(stats[None])), cfg.grid)
    depth, _ = model.infer(frames, poses, seq.mount)
    if model.backend_name in BACKENDS:
        np.testing.assert_allclose(depth, expected_depth[0].numpy(), atol=1e-6)
    else:  # bf16: nearly all directions the same
        assert np.mean(np.abs(depth - expected_depth[0].numpy()) < 0.5) > 0.9
    with pytest.raises(ValueError, match="planar layout"):
        model.infer_stats(stats)
