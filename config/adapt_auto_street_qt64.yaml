# The auto-label adaptation study (docs/training.md, tools/auto_adaptation.py): a robot the shipped
# model never saw, in scenes the offline labeller reads well. A Hesai QT64 dome (hesai-qt64, in no
# training set) 0.55 m up on a UGV, on streets and parking lots. The pool's recordings are auto-labelled
# (cad-train autolabel) and, for the rows that need them, labelled exactly; val picks nothing (the last
# epoch is scored); test scores.
#   cad-sim benchmark --config config/adapt_auto_street_qt64.yaml --out data/adapt_auto_street_qt64
name: adapt-auto-street-qt64
sequences:
  - {sequence: pool_street_1, scenario: street, seed: 7001, frames: 40, split: train, randomise: true, sensor: hesai-qt64, vehicle: ugv, sensor_height: 0.55}
  - {sequence: pool_parking_lot_2, scenario: parking_lot, seed: 7002, frames: 40, split: train, randomise: true, sensor: hesai-qt64, vehicle: ugv, sensor_height: 0.55}
  - {sequence: pool_street_3, scenario: street, seed: 7003, frames: 40, split: train, randomise: true, sensor: hesai-qt64, vehicle: ugv, sensor_height: 0.55}
  - {sequence: pool_parking_lot_4, scenario: parking_lot, seed: 7004, frames: 40, split: train, randomise: true, sensor: hesai-qt64, vehicle: ugv, sensor_height: 0.55}
  - {sequence: pool_street_5, scenario: street, seed: 7005, frames: 40, split: train, randomise: true, sensor: hesai-qt64, vehicle: ugv, sensor_height: 0.55}
  - {sequence: pool_parking_lot_6, scenario: parking_lot, seed: 7006, frames: 40, split: train, randomise: true, sensor: hesai-qt64, vehicle: ugv, sensor_height: 0.55}
  - {sequence: pool_street_7, scenario: street, seed: 7007, frames: 40, split: train, randomise: true, sensor: hesai-qt64, vehicle: ugv, sensor_height: 0.55}
  - {sequence: pool_parking_lot_8, scenario: parking_lot, seed: 7008, frames: 40, split: train, randomise: true, sensor: hesai-qt64, vehicle: ugv, sensor_height: 0.55}
  - {sequence: val_street_1, scenario: street, seed: 7101, frames: 20, split: val, randomise: true, sensor: hesai-qt64, vehicle: ugv, sensor_height: 0.55}
  - {sequence: test_street_1, scenario: street, seed: 7201, frames: 25, split: test, randomise: true, sensor: hesai-qt64, vehicle: ugv, sensor_height: 0.55}
  - {sequence: test_parking_lot_2, scenario: parking_lot, seed: 7202, frames: 25, split: test, randomise: true, sensor: hesai-qt64, vehicle: ugv, sensor_height: 0.55}
  - {sequence: test_street_3, scenario: street, seed: 7203, frames: 25, split: test, randomise: true, sensor: hesai-qt64, vehicle: ugv, sensor_height: 0.55}
