# The CPU-first preset at the paper's grid (R 15 m, 128 x 384, f = 4) on the CPU-first network
# (cad_train/training/model/cpu_net.py: per-pillar statistics from the native core, SAM at half resolution,
# depthwise-separable UNet down to 1/16 with the ray context there; docs/cpu_realtime.md), in the
# ground frame, without intensity (sensors disagree on its scale: docs/real_sensors.md). Trained on
# benchmarks v2 and v1 together (v1's unlabelled sequences semi-supervised), each sample mirrored
# and turned at random (exact for CAD labels): without them it overfitted v2 after 8 epochs. 30
# epochs take about 65 minutes on 2 cores. Not shipped yet: it runs in real time and beats the
# shipped cpu_v2 model on v1 and on the real streets, but scores below it on benchmark v2's test
# split and the KITTI scan (docs/results.md). The paper's sigma_g and entropy group for 128 radial
# bins; cross-entropy from about epoch 4.
name: cpu-rt
grid: {radius: 15.0, num_radial: 128, num_directions: 384, z_min: -3.0, z_max: 3.0, min_radius: 0.0}
model: {arch: cpu, num_history: 4, fusion: sam, head: cadloss, pillar_channels: 16, pillar_hidden: 16, embed_channels: 8,
        unet_channels: 16, use_intensity: false, deep_channels: [32, 64, 128], deep_blocks: [1, 2, 2], ray_context: true}
loss: {alpha: 1.0, beta: 0.01, sigma_g: 9.0, sigma_1: 1.0, mu_1: 4, sigma_2: 1.5, mu_2: 3,
       unlabeled_weight: 0.5, entropy_group: 8}
train: {epochs: 30, batch_size: 8, lr: 0.003, weight_decay: 0.0001, workers: 0, seed: 0, frame_stride: 2,
        augment: true}
