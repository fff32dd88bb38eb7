# The shipped model's preset (benchmark v2: mixed sensors, mounts and scenes). The CPU grid of
# cpu.yaml (64 x 192), points in the ground frame (cad_layer.ground) and no intensity: LiDAR makes
# scale it 0..1, 0..255 or not at all (the VLS-128 scan), and a model leaning on it breaks across
# sensors (docs/results.md, the real-scan ablation). Loss schedule as cpu.yaml, compressed to 10 epochs.
name: cpu-v2
grid: {radius: 15.0, num_radial: 64, num_directions: 192, z_min: -3.0, z_max: 3.0, min_radius: 0.0}
model: {num_history: 4, fusion: sam, head: cadloss, pillar_channels: 24, pillar_hidden: 24, embed_channels: 8,
        unet_channels: 16, use_intensity: false}
loss: {alpha: 1.0, beta: 0.01, sigma_g: 4.5, sigma_1: 1.5, mu_1: 3, sigma_2: 2.0, mu_2: 2,
       unlabeled_weight: 0.5, entropy_group: 4}
train: {epochs: 10, batch_size: 4, lr: 0.003, weight_decay: 0.0001, workers: 2, seed: 0, frame_stride: 2}
