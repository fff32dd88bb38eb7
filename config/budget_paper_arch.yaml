# The architecture comparison of docs/results.md: the paper's architecture (PointNet pillars, SAM,
# UNet, config/paper.yaml's widths) given the budget of budget_cpu_rt.yaml: 4 minutes of this
# 2-core machine at about 0.4 samples/s, so 2 epochs of 45 samples; same data, grid, losses.
name: budget-paper-arch
grid: {radius: 15.0, num_radial: 128, num_directions: 384, z_min: -3.0, z_max: 3.0, min_radius: 0.0}
model: {arch: paper, num_history: 4, fusion: sam, head: cadloss, pillar_channels: 64, pillar_hidden: 64, embed_channels: 32,
        unet_channels: 64, use_intensity: false}
loss: {alpha: 1.0, beta: 0.01, sigma_g: 9.0, sigma_1: 2.0, mu_1: 1, sigma_2: 2.0, mu_2: 1,
       unlabeled_weight: 0.5, entropy_group: 8}
train: {epochs: 2, batch_size: 8, lr: 0.003, weight_decay: 0.0001, workers: 0, seed: 0, frame_stride: 2,
        max_samples_per_epoch: 45}
