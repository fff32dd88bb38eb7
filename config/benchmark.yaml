# The standard cad-sim benchmark set: the data behind evaluation and the paper-style tables.
#   cad-sim benchmark --config config/benchmark.yaml --out data/benchmark
# Group A: urban outdoor (street, canal); group B: park and indoor (corridor, stair hall). The
# semi-supervised table trains on labelled A and adds unlabelled A or B (the paper's groups).
# 10 Hz frames; a VLP-16 on the UGV unless the sensor says otherwise. About 1 GB, a few minutes.
name: cad-sim-benchmark-v1
sequences:
  - {sequence: train_street_1, scenario: street, seed: 101, frames: 150, split: train, group: A}
  - {sequence: train_street_2, scenario: street, seed: 102, frames: 150, split: train, group: A,
     params: {ego_on: road, ego_speed: 1.8}}
  - {sequence: train_canal_1, scenario: canal, seed: 103, frames: 150, split: train, group: A}
  - {sequence: train_park_1, scenario: park, seed: 104, frames: 150, split: train, group: B}
  - {sequence: train_corridor_1, scenario: indoor_corridor, seed: 105, frames: 150, split: train, group: B}
  - {sequence: train_stairs_1, scenario: stair_hall, seed: 106, frames: 150, split: train, group: B}
  - {sequence: unlabeled_street, scenario: street, seed: 201, frames: 150, split: train, group: A, labeled: false}
  - {sequence: unlabeled_canal, scenario: canal, seed: 202, frames: 100, split: train, group: A, labeled: false}
  - {sequence: unlabeled_park, scenario: park, seed: 203, frames: 150, split: train, group: B, labeled: false}
  - {sequence: unlabeled_corridor, scenario: indoor_corridor, seed: 204, frames: 100, split: train, group: B,
     labeled: false}
  - {sequence: val_street, scenario: street, seed: 301, frames: 60, split: val, group: A}
  - {sequence: val_stairs, scenario: stair_hall, seed: 302, frames: 60, split: val, group: B}
  - {sequence: test_street, scenario: street, seed: 401, frames: 100, split: test, group: A}
  - {sequence: test_canal, scenario: canal, seed: 402, frames: 100, split: test, group: A}
  - {sequence: test_park, scenario: park, seed: 403, frames: 100, split: test, group: B}
  - {sequence: test_corridor, scenario: indoor_corridor, seed: 404, frames: 100, split: test, group: B}
  - {sequence: test_stairs, scenario: stair_hall, seed: 405, frames: 100, split: test, group: B}
