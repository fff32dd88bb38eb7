# The auto-label adaptation study on an unseen mount (docs/training.md, tools/auto_adaptation.py): a
# VLP-16 0.8 m up on a UGV, pitched 15 degrees down (a common mount for seeing the ground near the
# robot; the training worlds tilt their LiDARs by up to 5 degrees), on streets and parking lots. The
# recorded mount gives the tilt, so the model frame is level. The shipped model of stop 41 scores 63%
# on its test split.
#   cad-sim benchmark --config config/adapt_auto_tilt_vlp16.yaml --out data/adapt_auto_tilt_vlp16
name: adapt-auto-tilt-vlp16
sequences:
  - {sequence: pool_street_1, scenario: street, seed: 9001, frames: 40, split: train, randomise: true, sensor: vlp16, vehicle: ugv, sensor_height: 0.8, mount_tilt_deg: [0.0, 15.0]}
  - {sequence: pool_parking_lot_2, scenario: parking_lot, seed: 9002, frames: 40, split: train, randomise: true, sensor: vlp16, vehicle: ugv, sensor_height: 0.8, mount_tilt_deg: [0.0, 15.0]}
  - {sequence: pool_street_3, scenario: street, seed: 9003, frames: 40, split: train, randomise: true, sensor: vlp16, vehicle: ugv, sensor_height: 0.8, mount_tilt_deg: [0.0, 15.0]}
  - {sequence: pool_parking_lot_4, scenario: parking_lot, seed: 9004, frames: 40, split: train, randomise: true, sensor: vlp16, vehicle: ugv, sensor_height: 0.8, mount_tilt_deg: [0.0, 15.0]}
  - {sequence: pool_street_5, scenario: street, seed: 9005, frames: 40, split: train, randomise: true, sensor: vlp16, vehicle: ugv, sensor_height: 0.8, mount_tilt_deg: [0.0, 15.0]}
  - {sequence: pool_parking_lot_6, scenario: parking_lot, seed: 9006, frames: 40, split: train, randomise: true, sensor: vlp16, vehicle: ugv, sensor_height: 0.8, mount_tilt_deg: [0.0, 15.0]}
  - {sequence: pool_street_7, scenario: street, seed: 9007, frames: 40, split: train, randomise: true, sensor: vlp16, vehicle: ugv, sensor_height: 0.8, mount_tilt_deg: [0.0, 15.0]}
  - {sequence: pool_parking_lot_8, scenario: parking_lot, seed: 9008, frames: 40, split: train, randomise: true, sensor: vlp16, vehicle: ugv, sensor_height: 0.8, mount_tilt_deg: [0.0, 15.0]}
  - {sequence: val_street_1, scenario: street, seed: 9101, frames: 20, split: val, randomise: true, sensor: vlp16, vehicle: ugv, sensor_height: 0.8, mount_tilt_deg: [0.0, 15.0]}
  - {sequence: test_street_1, scenario: street, seed: 9201, frames: 25, split: test, randomise: true, sensor: vlp16, vehicle: ugv, sensor_height: 0.8, mount_tilt_deg: [0.0, 15.0]}
  - {sequence: test_parking_lot_2, scenario: parking_lot, seed: 9202, frames: 25, split: test, randomise: true, sensor: vlp16, vehicle: ugv, sensor_height: 0.8, mount_tilt_deg: [0.0, 15.0]}
  - {sequence: test_street_3, scenario: street, seed: 9203, frames: 25, split: test, randomise: true, sensor: vlp16, vehicle: ugv, sensor_height: 0.8, mount_tilt_deg: [0.0, 15.0]}
