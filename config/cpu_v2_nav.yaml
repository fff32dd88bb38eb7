# Fine-tuning the shipped model (cpu_v2) for closed-loop navigation: benchmark v2's training split
# plus navigation runs recorded by `cad-nav record` (drops and curbs approached head-on, tables,
# benches and barriers on the robot's path; their benchmark.yaml thins them, stride 4). Start from
# the shipped model with --init; the loss schedule at its end state (CE and the variance term on
# from the first epoch, as cpu_finetune.yaml), a lower learning rate, 4 epochs.
#   cad-train fit --data data/benchmark_v2 --data data/nav_train --config config/cpu_v2_nav.yaml \
#       --out runs/v2_nav --init models/cad_cpu_sim.pt
name: cpu-v2-nav
grid: {radius: 15.0, num_radial: 64, num_directions: 192, z_min: -3.0, z_max: 3.0, min_radius: 0.0}
model: {num_history: 4, fusion: sam, head: cadloss, pillar_channels: 24, pillar_hidden: 24, embed_channels: 8,
        unet_channels: 16, use_intensity: false}
loss: {alpha: 1.0, beta: 0.01, sigma_g: 4.5, sigma_1: 1.5, mu_1: -20, sigma_2: 2.0, mu_2: -20,
       unlabeled_weight: 0.5, entropy_group: 4}
train: {epochs: 4, batch_size: 4, lr: 0.001, weight_decay: 0.0001, workers: 2, seed: 0, frame_stride: 2}
