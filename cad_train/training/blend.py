"""`cad-train blend`: a fine-tuned checkpoint's weights pulled back towards the model it started from.

A weight-space ensemble (WiSE-FT, Wortsman et al., CVPR 2022): `keep * fine_tuned + (1 - keep) *
init`, parameter by parameter. It needs a fine-tune that started from `--init` (`cad-train fit
--init`), whose weights stay close enough to it that every blend is a working model. Measured here
(docs/navigation.md): a fine-tune on navigation runs learnt drops inside the blind ring and
blocked more of the real streets; kept at 0.7, it still sees most of those drops and blocks the
real streets as the shipped model does.
"""

from __future__ import annotations

from pathlib import Path

from cad_train.training.checkpoint import initial_weights, write_checkpoint
from cad_train.training.export import load_checkpoint


def blend_weights(fine_tuned: dict, init: dict, keep: float) -> dict:
    """`keep` of the fine-tuned weights and `1 - keep` of the init's; integer buffers (batch-norm
    counters) are the fine-tuned ones."""
    if not 0.0 <= keep <= 1.0:
        raise ValueError(f"keep must be within [0, 1], got {keep}")
    if fine_tuned.keys() != init.keys():
        raise ValueError(f"the two models have different parameters: {sorted(fine_tuned.keys() ^ init.keys())[:5]}")
    blended = {}
    for name, tuned in fine_tuned.items():
        start = init[name]
        if tuned.shape != start.shape:
            raise ValueError(f"{name}: shape {tuple(tuned.shape)} against {tuple(start.shape)} in the init")
        if tuned.is_floating_point():
            blended[name] = (keep * tuned.float() + (1.0 - keep) * start.float()).to(tuned.dtype)
        else:
            blended[name] = tuned.clone()
    return blended


def blend_checkpoint(checkpoint: Path, init: Path, keep: float, out: Path) -> Path:
    """A checkpoint that `cad-train export` takes; its training data records the blend."""
    net, _, state = load_checkpoint(checkpoint)
    try:
        start = initial_weights(Path(init), net)
    except KeyError as error:
        raise ValueError(f"{init}: not a model of this checkpoint's configuration (no {error})") from None
    blended = {k: v for k, v in state.items() if k not in ("optimizer", "scheduler")}  # not resumable
    blended["model"] = blend_weights(state["model"], start, keep)
    blended["data"] = dict(state.get("data", {})) | {
        "blend": {"fine_tuned": Path(checkpoint).name, "init": Path(init).name, "keep": keep}
    }
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_checkpoint(blended, out)
    return out
