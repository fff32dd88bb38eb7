"""Training side of the CAD obstacle layer: datasets, CADNet, losses, the cad-train CLI and export.

It builds on the runtime package (``cad_layer``) so that training, evaluation and the ROS node share
one pillarizer and one decoder.
"""

from cad_layer import __version__

__all__ = ["__version__"]
