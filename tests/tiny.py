"""A tiny dataset and config so training tests run in seconds on a CPU."""

import yaml

from cad_train.sim.generate import SequenceConfig, generate_sequence
from cad_train.training.config import CADConfig

TINY = {
    "name": "tiny",
    "grid": {"radius": 8.0, "num_radial": 16, "num_directions": 32},
    "model": {
        "num_history": 2,
        "fusion": "sam",
        "pillar_channels": 8,
        "pillar_hidden": 8,
        "embed_channels": 4,
        "unet_channels": 4,
    },
    "loss": {"sigma_g": 2.0, "sigma_1": 1.0, "mu_1": 1.0, "sigma_2": 1.0, "mu_2": 1.0, "entropy_group": 4},
    "train": {"epochs": 2, "batch_size": 2, "lr": 0.01, "workers": 0, "seed": 0},
}


def tiny_config(**sections) -> CADConfig:
    data = {k: dict(v) for k, v in TINY.items() if isinstance(v, dict)} | {"name": "tiny"}
    for section, values in sections.items():
        data[section].update(values)
    return CADConfig(**data)


def write_config(path, cfg: CADConfig):
    path.write_text(yaml.safe_dump(cfg.model_dump()))
    return path


def tiny_dataset(root, frames=8, scenario="indoor_corridor", sequence="00", seed=0, bag=None):
    config = SequenceConfig(
        scenario=scenario, frames=frames, seed=seed, sequence=sequence, radius=8.0, num_directions=64
    )
    return generate_sequence(config, root, bag)
