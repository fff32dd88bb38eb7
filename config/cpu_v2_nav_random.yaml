# Fine-tuning the shipped model (cpu_v2) for closed-loop navigation, with every recorded run on a
# different robot LiDAR and mount (`cad-nav record --sensor random`: benchmark v2's sensor list,
# 0.3-2.2 m up), so that "no ground near the robot, lower ground further out" is learnt against
# many blind rings rather than the VLP-16's alone (cpu_v2_nav.yaml, which taught it on one sensor
# and then read the real VLS-128 road's ring as a drop). Benchmark v2's training split plus those
# runs (drops and curbs approached head-on, tables, benches and barriers on the robot's path; their
# benchmark.yaml thins them, stride 4). Start from the cpu_v2 model with --init, as cpu_v2_nav; the
# shipped model is this fine-tune blended 0.7 with that init (docs/training.md, `cad-train blend`).
# cpu_v2_model.pt: `git show 904e55d:models/cad_cpu_sim.pt`.
#   cad-nav record --out data/nav_random --methods truth,cad --scenarios stairhall --seeds 100-103 --sensor random
#   cad-nav record --out data/nav_random --methods truth,cad --scenarios sidewalk,corridor --seeds 100-102 --sensor random
#   cad-train fit --data data/benchmark_v2 --data data/nav_random --config config/cpu_v2_nav_random.yaml \
#       --out runs/v2_nav_random --init cpu_v2_model.pt
#   cad-train blend runs/v2_nav_random/checkpoints/last.pt --init cpu_v2_model.pt --keep 0.7 --out runs/v2_nav_random/blend_0.7.pt
#   cad-train export runs/v2_nav_random/blend_0.7.pt --out models/cad_cpu_sim.pt
name: cpu-v2-nav-random
grid: {radius: 15.0, num_radial: 64, num_directions: 192, z_min: -3.0, z_max: 3.0, min_radius: 0.0}
model: {num_history: 4, fusion: sam, head: cadloss, pillar_channels: 24, pillar_hidden: 24, embed_channels: 8,
        unet_channels: 16, use_intensity: false}
loss: {alpha: 1.0, beta: 0.01, sigma_g: 4.5, sigma_1: 1.5, mu_1: -20, sigma_2: 2.0, mu_2: -20,
       unlabeled_weight: 0.5, entropy_group: 4}
train: {epochs: 4, batch_size: 4, lr: 0.001, weight_decay: 0.0001, workers: 2, seed: 0, frame_stride: 2}
