preset:
  name: cpu-rt-half
  grid:
    radius: 15.0
    num_radial: 128
    num_directions: 384
    z_min: -3.0
    z_max: 3.0
    min_radius: 0.0
  model:
    arch: cpu
    num_history: 4
    fusion: sam
    head: cadloss
    pillar_channels: 8
    pillar_hidden: 16
    embed_channels: 8
    unet_channels: 16
    deep_channels:
    - 32
    - 64
    - 128
    deep_blocks:
    - 1
    - 2
    - 2
    ray_context: true
    stem: half
    intensity_scale: 1.0
    use_intensity: false
  loss:
    alpha: 1.0
    beta: 0.01
    sigma_g: 9.0
    sigma_1: 1.0
    mu_1: 4.0
    sigma_2: 1.5
    mu_2: 3.0
    unlabeled_weight: 0.5
    entropy_group: 8
    unlabeled_mode: teacher
    teacher_decay: 0.99
    teacher_threshold: 0.7
    teacher_start: 1
  train:
    epochs: 1
    batch_size: 8
    lr: 0.002
    weight_decay: 0.0001
    workers: 0
    seed: 0
    labeled_fraction: 1.0
    labeled_share: null
    samples_per_epoch: null
    max_samples_per_epoch: null
    frame_stride: 1
    augment: false
    thin_points: 0.0
    min_label_confidence: 0.5
run_seed: 0
frames:
- 12
- 20
frame_stride: 2
pool: 384
start_pool: 32
epoch_samples: 2400
warmup_steps: 200
ema_decay: 0.999
soup_from: 753456
checkpoint_minutes: 10.0
val_worlds: 28
val_stride: 6
distinct_worlds: null
unobservable_weight: 1.0
history_repeat: 0.4
still_share: 0.15
mount_error_tilt_deg: 3.0
mount_error_height_m: 0.15
foliage_depth_m: 1.2
foliage_gaps: 0.4
low_curb_share: 0.5
sidewalk_cross_slope: 0.05
hedges: 0.6
head_on: 0.4
head_on_still: 0.3
tall_mounts: 0.4
tall_mounts_mast: true
tall_mount_streets: 0.25
tall_mount_bodies_stay: true
van_bodies: 0.3
tilted_mounts: 0.15
grass_on_its_ground: true
walkers_keep_clear: true
objects_on_the_ground: true
path_objects: 0.25
warm_start: cpu_rt_worlds
warm_started:
  run: cpu_rt_worlds
  samples: 85856
  tensors: 174 of 195
  parameters: 202,389 of 204,345
amended:
- samples: 58384
  utc: '2026-12-17T22:43:53Z'
  changes:
    mount_error_tilt_deg:
    - 0.0
    - 3.0
    mount_error_height_m:
    - 0.0
    - 0.15
- samples: 64136
  utc: '2026-12-17T22:55:09Z'
  changes:
    foliage_depth_m:
    - 0.0
    - 0.4
- samples: 73432
  utc: '2026-12-17T23:13:26Z'
  changes:
    low_curb_share:
    - 0.0
    - 0.5
    sidewalk_cross_slope:
    - 0.0
    - 0.05
- samples: 84832
  utc: '2026-12-17T23:29:03Z'
  changes:
    history_repeat:
    - 0.25
    - 0.4
- samples: 165696
  utc: '2026-12-18T02:15:27Z'
  changes:
    foliage_depth_m:
    - 0.4
    - 1.2
    hedges:
    - 0.0
    - 0.6
- samples: 175416
  utc: '2026-12-18T02:40:04Z'
  changes:
    foliage_gaps:
    - 0.0
    - 0.4
- samples: 222984
  utc: '2026-12-18T05:06:20Z'
  changes:
    head_on:
    - 0.0
    - 0.4
    tall_mounts:
    - 0.0
    - 0.3
- samples: 238344
  utc: '2026-12-18T05:42:11Z'
  changes:
    head_on_still:
    - 0.0
    - 0.3
- samples: 265304
  utc: '2026-12-18T07:32:59Z'
  changes:
    tall_mounts:
    - 0.3
    - 0.4
    tall_mounts_mast:
    - false
    - true
- samples: 336064
  utc: '2026-12-18T10:24:47Z'
  changes:
    tall_mount_streets:
    - 0.0
    - 0.25
- samples: 374040
  utc: '2026-12-18T13:32:37Z'
  changes:
    van_bodies:
    - 0.0
    - 0.3
- samples: 430536
  utc: '2026-12-18T16:37:23Z'
  changes:
    tilted_mounts:
    - 0.0
    - 0.15
- samples: 431472
  utc: '2026-12-18T16:47:30Z'
  changes:
    tall_mount_bodies_stay:
    - false
    - true
- samples: 497104
  utc: '2026-12-24T11:25:52Z'
  changes:
    grass_on_its_ground:
    - false
    - true
- samples: 529352
  utc: '2026-12-24T13:34:55Z'
  changes:
    path_objects:
    - 0.0
    - 0.25
- samples: 536824
  utc: '2026-12-24T13:50:36Z'
  changes:
    walkers_keep_clear:
    - false
    - true
- samples: 754728
  utc: '2026-12-24T22:18:57Z'
  changes:
    soup_from:
    - null
    - 753456
- samples: 855176
  utc: '2026-12-25T01:47:58Z'
  changes:
    objects_on_the_ground:
    - false
    - true
