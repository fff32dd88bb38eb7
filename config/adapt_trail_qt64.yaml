# The semi-supervised adaptation study (docs/training.md): a user's robot the shipped model never
# saw. A Hesai QT64 dome (hesai-qt64, in no training set: cad_train.sim.sensors.HELD_OUT_SENSORS)
# on a robot 0.3-1.2 m up, on trails (a scene kind benchmark v2 only tests on). The train pool
# gives 1%, 5% or 20% of its frames labelled and the rest unlabelled; val picks the epoch; test scores.
#   cad-sim benchmark --config config/adapt_trail_qt64.yaml --out data/adapt_trail_qt64
name: adapt-trail-qt64
sequences:
  - {sequence: pool_trail_1, scenario: trail, seed: 6001, frames: 50, split: train, randomise: true, sensor: hesai-qt64}
  - {sequence: pool_trail_2, scenario: trail, seed: 6002, frames: 50, split: train, randomise: true, sensor: hesai-qt64}
  - {sequence: pool_trail_3, scenario: trail, seed: 6003, frames: 50, split: train, randomise: true, sensor: hesai-qt64}
  - {sequence: pool_trail_4, scenario: trail, seed: 6004, frames: 50, split: train, randomise: true, sensor: hesai-qt64}
  - {sequence: pool_trail_5, scenario: trail, seed: 6005, frames: 50, split: train, randomise: true, sensor: hesai-qt64}
  - {sequence: pool_trail_6, scenario: trail, seed: 6006, frames: 50, split: train, randomise: true, sensor: hesai-qt64}
  - {sequence: pool_trail_7, scenario: trail, seed: 6007, frames: 50, split: train, randomise: true, sensor: hesai-qt64}
  - {sequence: pool_trail_8, scenario: trail, seed: 6008, frames: 50, split: train, randomise: true, sensor: hesai-qt64}
  - {sequence: pool_trail_9, scenario: trail, seed: 6009, frames: 50, split: train, randomise: true, sensor: hesai-qt64}
  - {sequence: pool_trail_10, scenario: trail, seed: 6010, frames: 50, split: train, randomise: true, sensor: hesai-qt64}
  - {sequence: pool_trail_11, scenario: trail, seed: 6011, frames: 50, split: train, randomise: true, sensor: hesai-qt64, params: {'paved': True}}
  - {sequence: pool_trail_12, scenario: trail, seed: 6012, frames: 50, split: train, randomise: true, sensor: hesai-qt64, params: {'paved': True}}
  - {sequence: val_trail_1, scenario: trail, seed: 6101, frames: 20, split: val, randomise: true, sensor: hesai-qt64}
  - {sequence: test_trail_1, scenario: trail, seed: 6201, frames: 25, split: test, randomise: true, sensor: hesai-qt64}
  - {sequence: test_trail_2, scenario: trail, seed: 6202, frames: 25, split: test, randomise: true, sensor: hesai-qt64}
  - {sequence: test_trail_3, scenario: trail, seed: 6203, frames: 25, split: test, randomise: true, sensor: hesai-qt64, params: {'paved': True}}
