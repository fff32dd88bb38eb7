# The architecture comparison of docs/results.md: the CPU-first network of cpu_rt.yaml given the same
# training budget as budget_paper_arch.yaml (4 minutes of this 2-core machine, from scratch, the
# same data, grid, losses and schedule; the cross-entropy term from epoch 1 as the budget is short).
name: budget-cpu-rt
grid: {radius: 15.0, num_radial: 128, num_directions: 384, z_min: -3.0, z_max: 3.0, min_radius: 0.0}
model: {arch: cpu, num_history: 4, fusion: sam, head: cadloss, pillar_channels: 16, pillar_hidden: 16, embed_channels: 8,
        unet_channels: 16, use_intensity: false, deep_channels: [32, 64, 128], deep_blocks: [1, 2, 2], ray_context: true}
loss: {alpha: 1.0, beta: 0.01, sigma_g: 9.0, sigma_1: 2.0, mu_1: 1, sigma_2: 2.0, mu_2: 1,
       unlabeled_weight: 0.5, entropy_group: 8}
train: {epochs: 3, batch_size: 8, lr: 0.003, weight_decay: 0.0001, workers: 0, seed: 0, frame_stride: 2}
