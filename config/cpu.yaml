# Small enough to train usefully on 2 CPU cores in under an hour: half the paper's radial and
# angular resolution (0.23 m, 1.9 deg), narrower channels, and the paper's loss schedule compressed
# from 400 epochs to 16: DisMSE alone for the first epochs, cross-entropy from about epoch 3, the
# variance term from about epoch 2. (With cross-entropy from epoch 8 of 12, as the paper's ratio
# would have it, the learning rate has decayed before it can act: 71% validation accuracy.)
name: cpu
grid: {radius: 15.0, num_radial: 64, num_directions: 192, z_min: -3.0, z_max: 3.0, min_radius: 0.0}
model: {num_history: 4, fusion: sam, head: cadloss, pillar_channels: 24, pillar_hidden: 24, embed_channels: 8,
        unet_channels: 16}
loss: {alpha: 1.0, beta: 0.01, sigma_g: 4.5, sigma_1: 1.5, mu_1: 3, sigma_2: 2.0, mu_2: 2,
       unlabeled_weight: 0.5, entropy_group: 4, unlabeled_mode: entropy}
train: {epochs: 16, batch_size: 4, lr: 0.003, weight_decay: 0.0001, workers: 2, seed: 0, frame_stride: 2}
