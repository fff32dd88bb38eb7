# The auto-label adaptation study on an unseen scene family (docs/training.md, tools/auto_adaptation.py):
# a VLP-16 robot at a warehouse's loading dock (cad_train.sim.scenarios.loading_dock: a 0.9-1.4 m
# drop along the dock edge, trailers backed up to some doors, pallets, pallet racks, forklifts and
# people), a family no training world has (cad_train.sim.draw.FAMILY_NAMES). Mount, tilt and driver
# artefacts are drawn per recording as benchmark v2 draws them.
#   cad-sim benchmark --config config/adapt_auto_dock_vlp16.yaml --out data/adapt_auto_dock_vlp16
name: adapt-auto-dock-vlp16
sequences:
  - {sequence: pool_dock_1, scenario: loading_dock, seed: 9301, frames: 40, split: train, randomise: true, sensor: vlp16}
  - {sequence: pool_dock_2, scenario: loading_dock, seed: 9302, frames: 40, split: train, randomise: true, sensor: vlp16}
  - {sequence: pool_dock_3, scenario: loading_dock, seed: 9303, frames: 40, split: train, randomise: true, sensor: vlp16}
  - {sequence: pool_dock_4, scenario: loading_dock, seed: 9304, frames: 40, split: train, randomise: true, sensor: vlp16}
  - {sequence: pool_dock_5, scenario: loading_dock, seed: 9305, frames: 40, split: train, randomise: true, sensor: vlp16}
  - {sequence: pool_dock_6, scenario: loading_dock, seed: 9306, frames: 40, split: train, randomise: true, sensor: vlp16}
  - {sequence: pool_dock_7, scenario: loading_dock, seed: 9307, frames: 40, split: train, randomise: true, sensor: vlp16}
  - {sequence: pool_dock_8, scenario: loading_dock, seed: 9308, frames: 40, split: train, randomise: true, sensor: vlp16}
  - {sequence: val_dock_1, scenario: loading_dock, seed: 9401, frames: 20, split: val, randomise: true, sensor: vlp16}
  - {sequence: test_dock_1, scenario: loading_dock, seed: 9501, frames: 25, split: test, randomise: true, sensor: vlp16}
  - {sequence: test_dock_2, scenario: loading_dock, seed: 9502, frames: 25, split: test, randomise: true, sensor: vlp16}
  - {sequence: test_dock_3, scenario: loading_dock, seed: 9503, frames: 25, split: test, randomise: true, sensor: vlp16}
