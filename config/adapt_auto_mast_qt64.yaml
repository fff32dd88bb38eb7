# The auto-label adaptation study on an unseen mount (docs/training.md, tools/auto_adaptation.py): a
# Hesai QT64 dome (in no training set) on a 2.4 m mast of a 2.5 m tall robot, above the training
# worlds' tallest mounts (1.2-2.2 m), on streets and parking lots. The shipped model of stop 41 scores
# 57% on its test split, against 95.5% for the same dome 0.55 m up (adapt_auto_street_qt64.yaml).
# The robot's body is given, not drawn: randomise puts a robot's body top 0.06-0.3 m below its LiDAR,
# which on a 2.4 m mast is a column hiding the ground out to 12 m (the ceiling was then 68%). Here it
# is 0.5 m tall and 0.7 x 0.6 m, the LiDAR 1.9 m above it; the other effects as a real driver has them.
#   cad-sim benchmark --config config/adapt_auto_mast_qt64.yaml --out data/adapt_auto_mast_qt64
name: adapt-auto-mast-qt64
sequences:
  - {sequence: pool_street_1, scenario: street, seed: 8001, frames: 40, split: train, randomise: true, sensor: hesai-qt64, vehicle: ugv, sensor_height: 2.4, vehicle_height: 2.5, effects: {ego_body: [0.35, 0.35, 0.3, 0.3, 1.9], dark_dropout: 0.2, mixed_pixels: 0.1, sweep_motion: true}}
  - {sequence: pool_parking_lot_2, scenario: parking_lot, seed: 8002, frames: 40, split: train, randomise: true, sensor: hesai-qt64, vehicle: ugv, sensor_height: 2.4, vehicle_height: 2.5, effects: {ego_body: [0.35, 0.35, 0.3, 0.3, 1.9], dark_dropout: 0.2, mixed_pixels: 0.1, sweep_motion: true}}
  - {sequence: pool_street_3, scenario: street, seed: 8003, frames: 40, split: train, randomise: true, sensor: hesai-qt64, vehicle: ugv, sensor_height: 2.4, vehicle_height: 2.5, effects: {ego_body: [0.35, 0.35, 0.3, 0.3, 1.9], dark_dropout: 0.2, mixed_pixels: 0.1, sweep_motion: true}}
  - {sequence: pool_parking_lot_4, scenario: parking_lot, seed: 8004, frames: 40, split: train, randomise: true, sensor: hesai-qt64, vehicle: ugv, sensor_height: 2.4, vehicle_height: 2.5, effects: {ego_body: [0.35, 0.35, 0.3, 0.3, 1.9], dark_dropout: 0.2, mixed_pixels: 0.1, sweep_motion: true}}
  - {sequence: pool_street_5, scenario: street, seed: 8005, frames: 40, split: train, randomise: true, sensor: hesai-qt64, vehicle: ugv, sensor_height: 2.4, vehicle_height: 2.5, effects: {ego_body: [0.35, 0.35, 0.3, 0.3, 1.9], dark_dropout: 0.2, mixed_pixels: 0.1, sweep_motion: true}}
  - {sequence: pool_parking_lot_6, scenario: parking_lot, seed: 8006, frames: 40, split: train, randomise: true, sensor: hesai-qt64, vehicle: ugv, sensor_height: 2.4, vehicle_height: 2.5, effects: {ego_body: [0.35, 0.35, 0.3, 0.3, 1.9], dark_dropout: 0.2, mixed_pixels: 0.1, sweep_motion: true}}
  - {sequence: pool_street_7, scenario: street, seed: 8007, frames: 40, split: train, randomise: true, sensor: hesai-qt64, vehicle: ugv, sensor_height: 2.4, vehicle_height: 2.5, effects: {ego_body: [0.35, 0.35, 0.3, 0.3, 1.9], dark_dropout: 0.2, mixed_pixels: 0.1, sweep_motion: true}}
  - {sequence: pool_parking_lot_8, scenario: parking_lot, seed: 8008, frames: 40, split: train, randomise: true, sensor: hesai-qt64, vehicle: ugv, sensor_height: 2.4, vehicle_height: 2.5, effects: {ego_body: [0.35, 0.35, 0.3, 0.3, 1.9], dark_dropout: 0.2, mixed_pixels: 0.1, sweep_motion: true}}
  - {sequence: val_street_1, scenario: street, seed: 8101, frames: 20, split: val, randomise: true, sensor: hesai-qt64, vehicle: ugv, sensor_height: 2.4, vehicle_height: 2.5, effects: {ego_body: [0.35, 0.35, 0.3, 0.3, 1.9], dark_dropout: 0.2, mixed_pixels: 0.1, sweep_motion: true}}
  - {sequence: test_street_1, scenario: street, seed: 8201, frames: 25, split: test, randomise: true, sensor: hesai-qt64, vehicle: ugv, sensor_height: 2.4, vehicle_height: 2.5, effects: {ego_body: [0.35, 0.35, 0.3, 0.3, 1.9], dark_dropout: 0.2, mixed_pixels: 0.1, sweep_motion: true}}
  - {sequence: test_parking_lot_2, scenario: parking_lot, seed: 8202, frames: 25, split: test, randomise: true, sensor: hesai-qt64, vehicle: ugv, sensor_height: 2.4, vehicle_height: 2.5, effects: {ego_body: [0.35, 0.35, 0.3, 0.3, 1.9], dark_dropout: 0.2, mixed_pixels: 0.1, sweep_motion: true}}
  - {sequence: test_street_3, scenario: street, seed: 8203, frames: 25, split: test, randomise: true, sensor: hesai-qt64, vehicle: ugv, sensor_height: 2.4, vehicle_height: 2.5, effects: {ego_body: [0.35, 0.35, 0.3, 0.3, 1.9], dark_dropout: 0.2, mixed_pixels: 0.1, sweep_motion: true}}
