# Fine-tuning the CPU preset (the second stage of the shipped model, docs/training.md): start from a
# `config/cpu.yaml` checkpoint with --init, every frame as a sample instead of every second, a
# lower learning rate, and the loss schedule already at its end state (cross-entropy and the
# variance term fully on from the first epoch), since the first stage has run through it.
name: cpu-finetune
grid: {radius: 15.0, num_radial: 64, num_directions: 192, z_min: -3.0, z_max: 3.0, min_radius: 0.0}
model: {num_history: 4, fusion: sam, head: cadloss, pillar_channels: 24, pillar_hidden: 24, embed_channels: 8,
        unet_channels: 16}
loss: {alpha: 1.0, beta: 0.01, sigma_g: 4.5, sigma_1: 1.5, mu_1: -20, sigma_2: 2.0, mu_2: -20,
       unlabeled_weight: 0.5, entropy_group: 4}
train: {epochs: 8, batch_size: 4, lr: 0.001, weight_decay: 0.0001, workers: 2, seed: 0, frame_stride: 1}
