"""Loading and running an exported CAD model with the metadata it carries.

The file (TorchScript, plus ONNX of the same network for models on per-pillar statistics) says what
it needs (grid, number of frames, input kind and layout, intensity scale, head), so a model cannot be
run with the wrong settings: a mismatch refuses to load, with the reason.
"""

from __future__ import annotations

import contextlib
import warnings
import zipfile
import zlib
from collections.abc import Sequence
from importlib.resources import files
from pathlib import Path

import numpy as np
import torch

from cad_layer import STAT_NAMES, pillar_stats, pillarize
from cad_layer.backends import BACKENDS, Backend, default_threads, make_backends, pick_fastest
from cad_layer.decode import decode_output
from cad_layer.ground import Mount, crop_ego_body
from cad_layer.model_meta import ModelMeta
from cad_layer.pillarize import PillarizedFrames


def _shipped_model() -> Path:
    """The pretrained default: the repository's models/ in a checkout (an editable install, whose
    installed copy would go stale when the model is replaced), else the copy a wheel installs beside
    this module (cad_layer/models/)."""
    checkout = Path(__file__).resolve().parents[1] / "models" / "cad_cpu_sim.pt"
    return checkout if checkout.exists() else Path(str(files("cad_layer") / "models" / "cad_cpu_sim.pt"))


FRAME_HELP = (
    "pass mount=cad_layer.Mount(height) (m of the LiDAR above the ground; roll_deg, pitch_deg for a tilted "
    "one) or sensor_height= for a level one: the model works in the ground frame below the LiDAR"
)
METADATA_FILE = "cad_model.json"
ONNX_FILE = "cad_model.onnx"  # the same network as ONNX, in models on per-pillar statistics
# The pretrained default, shipped in the package's models/ folder (docs/training.md says how it was made).
SHIPPED_MODEL = _shipped_model()


@contextlib.contextmanager
def quiet_torchscript():
    """torch 2.13 marks torch.jit (and the TorchScript-based ONNX exporter) deprecated; TorchScript is
    this project's artefact, so scripting, saving, loading and exporting run without the warning."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", category=DeprecationWarning, module=r"torch\.(jit|onnx)")
        for message in (r".*torch\.(jit|onnx).*", r".*TorchScript-based ONNX.*"):
            warnings.filterwarnings("ignore", message=message, category=DeprecationWarning)
        yield


def jit_load(path: Path, extra: dict, device: torch.device):
    with quiet_torchscript():
        return torch.jit.load(str(path), map_location=device, _extra_files=extra)


def archive_kind(path: Path) -> str:
    """What a .pt file is, from its zip directory: "model" (TorchScript with this project's
    metadata, `cad-train export`), "scripted" (TorchScript without it), "checkpoint" (torch.save, as
    cad-train writes training state), or "not a zip" (truncated, or another file)."""
    try:
        with zipfile.ZipFile(path) as archive:
            names = archive.namelist()
    except (zipfile.BadZipFile, EOFError, ValueError):
        return "not a zip"
    if any(n.endswith("constants.pkl") for n in names):
        return "model" if any(n.endswith(f"extra/{METADATA_FILE}") for n in names) else "scripted"
    return "checkpoint" if any(n.endswith("data.pkl") for n in names) else "not a zip"


def check_archive(path: Path) -> None:
    """A model file is a zip whose entries carry CRC-32s; torch.jit.load does not check them, and a
    file damaged in the weights (a partial copy, a bad disk) would load and predict garbage. A
    training checkpoint where a model is needed is named as such, with the command that exports it."""
    kind = archive_kind(path)
    if kind == "checkpoint":
        raise ValueError(f"{path} is a training checkpoint, not an exported model: export it first: "
                         f"cad-train export {path} --out model.pt")  # fmt: skip
    try:
        with zipfile.ZipFile(path) as archive:
            damaged = archive.testzip()
    except (zipfile.BadZipFile, zlib.error, EOFError, ValueError) as error:
        raise ValueError(f"{path} is not a TorchScript CAD model: {error} (truncated or not a model?)") from None
    if damaged is not None:
        raise ValueError(f"{path} is corrupt: {damaged} fails its CRC-32 check (a partial copy or a damaged disk?)")


class CADModel:
    """An exported CAD model ready to run: `infer(frames, poses)` -> (depths m, confidence) per direction.

    `backend` (models on per-pillar statistics): "auto" times the installed backends at load and
    keeps the fastest; or one of cad_layer.backends.BACKENDS. `backend_name` says which runs."""

    def __init__(
        self,
        module: torch.jit.ScriptModule,
        meta: ModelMeta,
        device: torch.device,
        onnx: bytes | None = None,
        backend: str = "auto",
        threads: int | None = None,
    ):
        self.module, self.meta, self.device = module, meta, device
        self.grid = meta.grid
        self.num_frames = meta.num_frames
        self.regression = meta.regression
        self.input_kind = meta.input
        self.stats_layout = meta.stats_layout
        self.backend_timings: dict[str, float] = {}
        self.backend: Backend | None = None
        threads = threads or default_threads()
        if self.device.type == "cpu":
            torch.set_num_threads(threads)  # TorchScript's intra-op pool (process-wide), as the others get
        if self.input_kind == "pillar_stats":
            self.backend = self._choose_backend(backend, onnx, threads)
        elif backend not in ("auto", "torchscript"):
            raise ValueError(f"backend {backend!r}: this model reads points and runs on TorchScript only")

    @property
    def backend_name(self) -> str:
        return "torchscript" if self.backend is None else self.backend.name

    def _choose_backend(self, name: str, onnx: bytes | None, threads: int) -> Backend:
        if name != "auto" and name not in BACKENDS:
            raise ValueError(f"backend must be auto or one of {', '.join(BACKENDS)}, got {name!r}")
        backends, skipped = make_backends(
            BACKENDS if name == "auto" else (name,), self.module, onnx, self.device, threads
        )
        if not backends:
            raise ValueError(f"backend {name!r} cannot run here: {skipped[name]}")
        if len(backends) == 1:
            return backends[0]
        example = np.zeros((1, *self.stats_shape), np.float32)
        best, self.backend_timings = pick_fastest(backends, example)
        return best

    @classmethod
    def load(cls, path: str | Path, device: str = "cpu", backend: str = "auto", threads: int | None = None) -> CADModel:
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"no model file at {path}")
        if device == "cuda" and not torch.cuda.is_available():
            raise ValueError("device cuda requested but no CUDA device is available")
        check_archive(path)
        extra = {METADATA_FILE: "", ONNX_FILE: ""}
        try:
            module = jit_load(path, extra, torch.device(device))
        except RuntimeError as error:
            raise ValueError(f"{path} is not a TorchScript CAD model: {str(error).splitlines()[0]}") from error
        if not extra[METADATA_FILE]:
            raise ValueError(f"{path} carries no {METADATA_FILE}: export it with `cad-train export`")
        meta = ModelMeta.read(extra[METADATA_FILE], path)
        module.eval()
        onnx = extra[ONNX_FILE] or None
        return cls(module, meta, torch.device(device), onnx if isinstance(onnx, bytes) else None, backend, threads)

    def _result(self, output: torch.Tensor) -> tuple[np.ndarray, np.ndarray]:
        depth, confidence = decode_output(output, self.grid, self.regression, self.meta.decode_quantile)
        if confidence is None:
            confidence = torch.ones_like(depth)
        return depth[0].cpu().numpy().astype(np.float64), confidence[0].cpu().numpy().astype(np.float64)

    @torch.no_grad()
    def infer_pillarized(self, batch: PillarizedFrames) -> tuple[np.ndarray, np.ndarray]:
        features = torch.from_numpy(batch.features).to(self.device)
        index = torch.from_numpy(batch.pillar_index).to(self.device)
        return self._result(self.module(features, index, 1))

    @property
    def stats_shape(self) -> tuple[int, ...]:
        """The statistics the network reads, one sample: pillar_stats of num_frames frames in the
        model's layout (channels last: (f+1, N_r, N_phi, S); planar: (f+1, S, N_r, N_phi))."""
        g, s = self.grid, len(STAT_NAMES)
        if self.stats_layout == "planar":
            return (self.num_frames, s, g.num_radial, g.num_directions)
        return (self.num_frames, g.num_radial, g.num_directions, s)

    @torch.no_grad()
    def infer_stats(self, stats: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """`stats`: cad_layer.pillar_stats of num_frames frames in the model's layout (stats_shape)."""
        if stats.shape != self.stats_shape:
            raise ValueError(f"statistics of shape {stats.shape}; this model reads {self.stats_shape} "
                             f"({self.stats_layout} layout)")  # fmt: skip
        return self._result(torch.from_numpy(self.backend.run(stats[None])))

    def infer(
        self,
        frames: Sequence[np.ndarray],
        poses: Sequence[np.ndarray],
        mount: Mount | None = None,
        ego_box: tuple[float, float, float, float] | None = None,
        *,
        sensor_height: float | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """frames[0] is the current scan; with fewer than num_frames the oldest one repeats (as in
        training at the start of a sequence), with more the oldest are dropped. The points are moved
        into the ground frame below the LiDAR by its `mount` (height and tilt, cad_layer.ground.Mount);
        `sensor_height=` alone stands for a level mount at that height. One of them is required.
        `ego_box` (front, back, left, right, m around the LiDAR's axis) crops the robot's own returns
        from every frame (cad_layer.ground)."""
        if mount is None and sensor_height is not None:
            mount = Mount(sensor_height, source="sensor_height")
        if not isinstance(mount, Mount):
            raise ValueError(f"no sensor height (mount={mount!r}): {FRAME_HELP}")
        model_frame = mount.model_frame()
        if len(frames) == 0 or len(frames) != len(poses):
            raise ValueError(f"need as many poses as frames, at least one; got {len(frames)} and {len(poses)}")
        frames, poses = list(frames[: self.num_frames]), list(poses[: self.num_frames])
        if ego_box is not None:
            frames = [crop_ego_body(np.asarray(f), ego_box) for f in frames]
        while len(frames) < self.num_frames:
            frames.append(frames[-1])
            poses.append(poses[-1])
        if self.input_kind == "pillar_stats":
            return self.infer_stats(pillar_stats(frames, poses, self.grid, model_frame, self.stats_layout))
        return self.infer_pillarized(pillarize(frames, poses, self.grid, model_frame))
