"""CADNet (paper, Methods): PointNet pillars -> multi-frame fusion (SAM) -> circular UNet -> logits."""

from cad_train.model.cadnet import CADNet

__all__ = ["CADNet"]
