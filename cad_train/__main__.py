"""`python -m cad_train ...` runs the cad-train CLI (torchrun -m cad_train fit ... for DDP)."""

from cad_train.cli.train import app

app()
