"""cad-sim: a procedural 2.5D world, a LiDAR ray caster (native) and exact CAD ground truth."""
