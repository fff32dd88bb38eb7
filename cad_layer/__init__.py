"""CAD obstacle layer: Circular Accessible Depth from LiDAR for ground robots.

The runtime side: the native pillarizer and PointCloud2 decoder (``cad_layer._native``) and their
typed wrappers. Nothing in this package imports ROS except the node modules that say so.
"""

from cad_layer._native import __version__
from cad_layer.grid import GridSpec
from cad_layer.ground import Mount
from cad_layer.pillarize import FEATURE_NAMES, STAT_NAMES, STATS_LAYOUTS, PillarizedFrames, pillar_stats, pillarize
from cad_layer.pointcloud2 import pointcloud2_to_array

__all__ = [
    "FEATURE_NAMES",
    "GridSpec",
    "Mount",
    "PillarizedFrames",
    "STAT_NAMES",
    "STATS_LAYOUTS",
    "__version__",
    "pillar_stats",
    "pillarize",
    "pointcloud2_to_array",
]
