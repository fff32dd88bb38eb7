# The shipped model's long-lived run (cad-train run cpu_rt_worlds): the CPU-first network at the
# paper's grid (config/cpu_rt.yaml's model), trained on worlds drawn anew for every short sequence
# (cad_train/sim/draw.py) instead of benchmark v2's 40. The loss schedule counts epochs of 2,400
# samples seen (v2's training set), so cross-entropy joins as it did in cpu_rt.yaml.
preset:
  name: cpu-rt-worlds
  grid: {radius: 15.0, num_radial: 128, num_directions: 384, z_min: -3.0, z_max: 3.0, min_radius: 0.0}
  model: {arch: cpu, num_history: 4, fusion: sam, head: cadloss, pillar_channels: 16, pillar_hidden: 16,
          embed_channels: 8, unet_channels: 16, use_intensity: false, deep_channels: [32, 64, 128],
          deep_blocks: [1, 2, 2], ray_context: true}
  loss: {alpha: 1.0, beta: 0.01, sigma_g: 9.0, sigma_1: 1.0, mu_1: 4, sigma_2: 1.5, mu_2: 3,
         unlabeled_weight: 0.5, entropy_group: 8}
  train: {epochs: 1, batch_size: 8, lr: 0.002, weight_decay: 0.0001, workers: 0, seed: 0}
run_seed: 0
frames: [12, 20]
frame_stride: 2
pool: 384
start_pool: 32
epoch_samples: 2400
warmup_steps: 200
ema_decay: 0.999
checkpoint_minutes: 10
val_worlds: 28
val_stride: 6
# A quarter of the drawn samples keep only 0-3 of their 4 history frames, the older slots repeating
# the oldest kept one, as the runtime fills them for its first clouds. Taken on at 58,632 samples
# (`--amend`): before it, a start (history = the frame repeated) scored 64% on the run's own
# validation worlds against 87% further on, and saw through nearly everything on SemanticKITTI.
history_repeat: 0.25
