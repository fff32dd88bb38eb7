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
    lr: 0.0005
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
soup_from: 16000
checkpoint_minutes: 10.0
val_worlds: 28
val_stride: 6
distinct_worlds: null
unobservable_weight: 1.0
history_repeat: 0.4
still_share: 0.15
mount_error_tilt_deg: 3.0
mount_error_height_m: 0.15
foliage_depth_m: 0.4
foliage_gaps: 0.0
low_curb_share: 0.5
low_curb_heights_m:
- 0.085
- 0.11
sidewalk_cross_slope: 0.0
hedges: 0.0
head_on: 0.1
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
objects_off_the_path: true
path_objects: 0.25
warm_start: models/cad_cpu_sim.pt
first_world: 1000000
schedule_from: 624344
warm_started:
  model: models/cad_cpu_sim.pt
  tensors: 195 of 195
  parameters: 204,345 of 204,345
amended: []
