# Benchmark v2: mixed sensors, mounts and scenes (the shipped model's training and test data).
#   cad-sim benchmark --config config/benchmark_v2.yaml --out data/benchmark_v2
# `randomise: true` draws the sensor (unless given), platform, mount height (robots 0.3-1.2 m, cars
# 1.5-2.2 m), tilt (up to 5 deg), driver artefacts and scene parameters from the sequence's seed
# (cad_train/sim/randomise.py); the drawn values are written into the saved benchmark.yaml and each
# meta.json. v1 (config/benchmark.yaml) stays as it was. Written by tools/benchmark_v2_list.py.
name: cad-sim-benchmark-v2
sequences:
  - {sequence: train_street_1, scenario: street, seed: 1001, frames: 60, split: train, group: A, randomise: true, sensor: hdl64}
  - {sequence: train_street_2, scenario: street, seed: 1002, frames: 60, split: train, group: A, randomise: true, sensor: hdl64}
  - {sequence: train_street_3, scenario: street, seed: 1003, frames: 60, split: train, group: A, randomise: true, sensor: hdl64}
  - {sequence: train_street_4, scenario: street, seed: 1004, frames: 60, split: train, group: A, randomise: true, sensor: os1-128}
  - {sequence: train_street_5, scenario: street, seed: 1005, frames: 60, split: train, group: A, randomise: true, sensor: vls128}
  - {sequence: train_street_6, scenario: street, seed: 1006, frames: 60, split: train, group: A, randomise: true, sensor: os1-32-gradient}
  - {sequence: train_street_7, scenario: street, seed: 1007, frames: 60, split: train, group: A, randomise: true, sensor: vlp16}
  - {sequence: train_street_8, scenario: street, seed: 1008, frames: 60, split: train, group: A, randomise: true, sensor: os2-64}
  - {sequence: train_street_9, scenario: street, seed: 1009, frames: 60, split: train, group: A, randomise: true, sensor: os1-64}
  - {sequence: train_street_10, scenario: street, seed: 1010, frames: 60, split: train, group: A, randomise: true}
  - {sequence: train_street_11, scenario: street, seed: 1011, frames: 60, split: train, group: A, randomise: true}
  - {sequence: train_street_12, scenario: street, seed: 1012, frames: 60, split: train, group: A, randomise: true}
  - {sequence: train_street_13, scenario: street, seed: 1013, frames: 60, split: train, group: A, randomise: true}
  - {sequence: train_street_14, scenario: street, seed: 1014, frames: 60, split: train, group: A, randomise: true}
  - {sequence: train_street_15, scenario: street, seed: 1015, frames: 60, split: train, group: A, randomise: true}
  - {sequence: train_street_16, scenario: street, seed: 1016, frames: 60, split: train, group: A, randomise: true}
  - {sequence: train_street_17, scenario: street, seed: 1017, frames: 60, split: train, group: A, randomise: true}
  - {sequence: train_street_18, scenario: street, seed: 1018, frames: 60, split: train, group: A, randomise: true}
  - {sequence: train_street_19, scenario: street, seed: 1019, frames: 60, split: train, group: A, randomise: true}
  - {sequence: train_street_20, scenario: street, seed: 1020, frames: 60, split: train, group: A, randomise: true}
  - {sequence: train_canal_1, scenario: canal, seed: 1021, frames: 60, split: train, group: A, randomise: true, sensor: vlp32c}
  - {sequence: train_canal_2, scenario: canal, seed: 1022, frames: 60, split: train, group: A, randomise: true, sensor: hdl32e}
  - {sequence: train_canal_3, scenario: canal, seed: 1023, frames: 60, split: train, group: A, randomise: true, sensor: pandar64}
  - {sequence: train_canal_4, scenario: canal, seed: 1024, frames: 60, split: train, group: A, randomise: true, sensor: os2-32}
  - {sequence: train_canal_5, scenario: canal, seed: 1025, frames: 60, split: train, group: A, randomise: true}
  - {sequence: train_park_1, scenario: park, seed: 1026, frames: 60, split: train, group: B, randomise: true, sensor: os2-128}
  - {sequence: train_park_2, scenario: park, seed: 1027, frames: 60, split: train, group: B, randomise: true, sensor: os0-64}
  - {sequence: train_park_3, scenario: park, seed: 1028, frames: 60, split: train, group: B, randomise: true, sensor: vlp16}
  - {sequence: train_park_4, scenario: park, seed: 1029, frames: 60, split: train, group: B, randomise: true, sensor: os1-32}
  - {sequence: train_park_5, scenario: park, seed: 1030, frames: 60, split: train, group: B, randomise: true}
  - {sequence: train_park_6, scenario: park, seed: 1031, frames: 60, split: train, group: B, randomise: true}
  - {sequence: train_park_7, scenario: park, seed: 1032, frames: 60, split: train, group: B, randomise: true}
  - {sequence: train_indoor_corridor_1, scenario: indoor_corridor, seed: 1033, frames: 60, split: train, group: B, randomise: true, sensor: livox-mid360}
  - {sequence: train_indoor_corridor_2, scenario: indoor_corridor, seed: 1034, frames: 60, split: train, group: B, randomise: true, sensor: os0-128}
  - {sequence: train_indoor_corridor_3, scenario: indoor_corridor, seed: 1035, frames: 60, split: train, group: B, randomise: true}
  - {sequence: train_indoor_corridor_4, scenario: indoor_corridor, seed: 1036, frames: 60, split: train, group: B, randomise: true}
  - {sequence: train_stair_hall_1, scenario: stair_hall, seed: 1037, frames: 60, split: train, group: B, randomise: true, sensor: pandar-xt32}
  - {sequence: train_stair_hall_2, scenario: stair_hall, seed: 1038, frames: 60, split: train, group: B, randomise: true, sensor: os0-32}
  - {sequence: train_stair_hall_3, scenario: stair_hall, seed: 1039, frames: 60, split: train, group: B, randomise: true}
  - {sequence: train_stair_hall_4, scenario: stair_hall, seed: 1040, frames: 60, split: train, group: B, randomise: true}
  - {sequence: val_street_1, scenario: street, seed: 3000, frames: 20, split: val, group: A, randomise: true, sensor: hdl64}
  - {sequence: val_park_2, scenario: park, seed: 3001, frames: 20, split: val, group: B, randomise: true}
  - {sequence: val_stair_hall_3, scenario: stair_hall, seed: 3002, frames: 20, split: val, group: B, randomise: true}
  - {sequence: val_street_4, scenario: street, seed: 3003, frames: 20, split: val, group: A, randomise: true, sensor: os1-64}
  - {sequence: test_street_hdl64, scenario: street, seed: 4000, frames: 25, split: test, group: A, randomise: true, sensor: hdl64}
  - {sequence: test_street_vls128, scenario: street, seed: 4001, frames: 25, split: test, group: A, randomise: true, sensor: vls128}
  - {sequence: test_street_os1128, scenario: street, seed: 4002, frames: 25, split: test, group: A, randomise: true, sensor: os1-128}
  - {sequence: test_street_os132gradient, scenario: street, seed: 4003, frames: 25, split: test, group: A, randomise: true, sensor: os1-32-gradient}
  - {sequence: test_street_pandar64, scenario: street, seed: 4004, frames: 25, split: test, group: A, randomise: true, sensor: pandar64}
  - {sequence: test_street_vlp16, scenario: street, seed: 4005, frames: 25, split: test, group: A, randomise: true, sensor: vlp16}
  - {sequence: test_canal_vlp32c, scenario: canal, seed: 4006, frames: 25, split: test, group: A, randomise: true, sensor: vlp32c}
  - {sequence: test_park_hdl32e, scenario: park, seed: 4007, frames: 25, split: test, group: B, randomise: true, sensor: hdl32e}
  - {sequence: test_park_os064, scenario: park, seed: 4008, frames: 25, split: test, group: B, randomise: true, sensor: os0-64}
  - {sequence: test_indoor_corridor_os0128, scenario: indoor_corridor, seed: 4009, frames: 25, split: test, group: B, randomise: true, sensor: os0-128}
  - {sequence: test_indoor_corridor_livoxmid360, scenario: indoor_corridor, seed: 4010, frames: 25, split: test, group: B, randomise: true, sensor: livox-mid360}
  - {sequence: test_stair_hall_vlp16, scenario: stair_hall, seed: 4011, frames: 25, split: test, group: B, randomise: true, sensor: vlp16}
  - {sequence: test_stair_hall_pandarxt32, scenario: stair_hall, seed: 4012, frames: 25, split: test, group: B, randomise: true, sensor: pandar-xt32}
  - {sequence: test_street_os264, scenario: street, seed: 4013, frames: 25, split: test, group: A, randomise: true, sensor: os2-64}
  - {sequence: test_trail_os164, scenario: trail, seed: 4100, frames: 25, split: test, group: B, randomise: true, sensor: os1-64}
  - {sequence: test_trail_paved_vlp16, scenario: trail, seed: 4101, frames: 25, split: test, group: B, randomise: true, sensor: vlp16, params: {'paved': True}}
  - {sequence: test_parking_lot_hdl64, scenario: parking_lot, seed: 4102, frames: 25, split: test, group: A, randomise: true, sensor: hdl64}
  - {sequence: test_parking_lot_os064, scenario: parking_lot, seed: 4103, frames: 25, split: test, group: A, randomise: true, sensor: os0-64}
