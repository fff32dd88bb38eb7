# The paper's size (Experiments): R 15 m, 128 x 384 sector pillars, f = 4 history frames, SAM and
# CADLoss with the paper's schedule (the cross-entropy term arrives around epoch 250).
name: paper
grid: {radius: 15.0, num_radial: 128, num_directions: 384, z_min: -3.0, z_max: 3.0, min_radius: 0.0}
model: {num_history: 4, fusion: sam, head: cadloss, pillar_channels: 64, pillar_hidden: 64, embed_channels: 32,
        unet_channels: 64}
loss: {alpha: 1.0, beta: 0.01, sigma_g: 9.0, sigma_1: 0.04, mu_1: 250, sigma_2: 0.1, mu_2: 100,
       unlabeled_weight: 0.5, entropy_group: 8, unlabeled_mode: entropy}
train: {epochs: 400, batch_size: 8, lr: 0.002, weight_decay: 0.0001, workers: 4, seed: 0}
