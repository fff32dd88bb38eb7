"""`cad-train blend`: a fine-tuned checkpoint's weights pulled back towards the model it started from.

A weight-space ensemble (WiSE-FT, Wortsman et al., CVPR 2022): `keep * fine_tuned + (1 - keep) *
init`, parameter by parameter. It needs a fine-tune that started from `--init` (`cad-train fit
--init`), whose weights stay close enough to it that every blend is a working model. Measured here
(docs/navigation.md): a fine-tune on navigation runs learnt drops inside the blind ring and
blocked more of the real streets; kept at 0.7, it still sees most of those drops and blocks the
real streets as the shipped model does.

`cad-train soup` is the same mean over several checkpoints: states of one long run kept sessions
apart (a model soup, Wortsman et al., ICML 2022).
"""

from __future__ import annotations

from pathlib import Path

from cad_train.training.checkpoint import initial_weights, write_checkpoint
from cad_train.training.export import load_checkpoint


def mean_weights(states: list[dict], shares: list[float]) -> dict:
    """The weighted mean of state dicts, parameter by parameter (`shares` sum to 1); integer buffers
    (batch-norm counters) are the first state's."""
    if len(states) != len(shares) or not states:
        raise ValueError(f"{len(states)} states and {len(shares)} shares")
    if min(shares) < 0.0 or abs(sum(shares) - 1.0) > 1e-6:
        raise ValueError(f"the shares must be >= 0 and sum to 1, got {list(shares)}")
    first = states[0]
    for other in states[1:]:
        if other.keys() != first.keys():
            raise ValueError(f"the models have different parameters: {sorted(first.keys() ^ other.keys())[:5]}")
        for name, value in first.items():
            if other[name].shape != value.shape:
                raise ValueError(f"{name}: shape {tuple(other[name].shape)} against {tuple(value.shape)}")
    mean = {}
    for name, value in first.items():
        if value.is_floating_point():
            total = sum(share * state[name].float() for share, state in zip(shares, states, strict=True))
            mean[name] = total.to(value.dtype)
        else:
            mean[name] = value.clone()
    return mean


def blend_weights(fine_tuned: dict, init: dict, keep: float) -> dict:
    """`keep` of the fine-tuned weights and `1 - keep` of the init's; integer buffers are the
    fine-tuned ones."""
    if not 0.0 <= keep <= 1.0:
        raise ValueError(f"keep must be within [0, 1], got {keep}")
    return mean_weights([fine_tuned, init], [keep, 1.0 - keep])


def blend_checkpoint(checkpoint: Path, init: Path, keep: float, out: Path) -> Path:
    """A checkpoint that `cad-train export` takes; its training data records the blend."""
    net, _, state = load_checkpoint(checkpoint)
    try:
        start = initial_weights(Path(init), net)
    except KeyError as error:
        raise ValueError(f"{init}: not a model of this checkpoint's configuration (no {error})") from None
    record = {"fine_tuned": Path(checkpoint).name, "init": Path(init).name, "keep": keep}
    return _write_model(state, blend_weights(state["model"], start, keep), {"blend": record}, out)


def _write_model(state: dict, weights: dict, record: dict, out: Path) -> Path:
    """`state` with `weights` and `record` joined to its training data, without its optimiser (a
    model, not a run to resume), written to `out`."""
    written = {k: v for k, v in state.items() if k not in ("optimizer", "scheduler")}
    written["model"] = weights
    written["data"] = dict(state.get("data", {})) | record
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_checkpoint(written, out)
    return out


def soup_checkpoints(checkpoints: list[Path], out: Path, shares: list[float] | None = None) -> Path:
    """A checkpoint that `cad-train export` takes: the weighted mean (default: the plain mean) of
    several checkpoints' weights, states of one run kept sessions apart (docs/training.md, stop 48:
    a soup of states far apart lands at the good end of the real gates). Its training data is the
    first checkpoint's, with the soup recorded: each checkpoint's name, share and samples seen."""
    if len(checkpoints) < 2:
        raise ValueError(f"a soup needs two checkpoints or more, got {len(checkpoints)}")
    shares = [1.0] * len(checkpoints) if shares is None else list(shares)
    if len(shares) != len(checkpoints):
        raise ValueError(f"{len(shares)} shares for {len(checkpoints)} checkpoints")
    total = sum(shares)
    if min(shares) < 0.0 or total <= 0.0:
        raise ValueError(f"the shares must be >= 0 with a positive sum, got {shares}")
    shares = [share / total for share in shares]
    loaded = [load_checkpoint(path)[2] for path in checkpoints]
    for path, state in zip(checkpoints[1:], loaded[1:], strict=True):
        if state["config"] != loaded[0]["config"]:
            raise ValueError(f"{path}: not of {Path(checkpoints[0]).name}'s configuration (grid, model or preset)")
    weights = mean_weights([state["model"] for state in loaded], shares)
    record = [
        {"checkpoint": Path(path).name, "share": round(share, 6), "samples": state.get("data", {}).get("samples")}
        for path, share, state in zip(checkpoints, shares, loaded, strict=True)
    ]
    return _write_model(loaded[0], weights, {"soup": record}, out)
