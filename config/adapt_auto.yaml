# Adapting the shipped model to your robot with no hand labels (docs/training.md, "Adapt with no hand
# labels"): the robot's own recordings, labelled offline by `cad-train autolabel` (a static map of
# each window of frames: it sees the past and the future of every frame). The grid and network are
# the shipped model's, as in adapt.yaml; every frame is labelled, so there is no labelled share and
# no teacher. Directions the labeller is unsure of (its .confidence sidecar below
# min_label_confidence) do not count in the loss. An epoch is 320 draws, mirrored and turned.
#   cad-train autolabel run.bag --out data/auto/sequences/run
#   cad-train fit --config config/adapt_auto.yaml --init models/cad_cpu_sim.pt --data data/auto --out runs/adapt_auto
name: adapt-auto
grid: {radius: 15.0, num_radial: 128, num_directions: 384, z_min: -3.0, z_max: 3.0, min_radius: 0.0}
model: {arch: cpu, num_history: 4, fusion: sam, head: cadloss, pillar_channels: 8, pillar_hidden: 16,
        embed_channels: 8, unet_channels: 16, use_intensity: false, stem: half, deep_channels: [32, 64, 128],
        deep_blocks: [1, 2, 2], ray_context: true}
loss: {alpha: 1.0, beta: 0.01, sigma_g: 9.0, sigma_1: 1.5, mu_1: -20, sigma_2: 2.0, mu_2: -20,
       unlabeled_weight: 0.5, entropy_group: 8, unlabeled_mode: teacher, teacher_decay: 0.99, teacher_threshold: 0.7,
       teacher_start: 1}
train: {epochs: 4, batch_size: 4, lr: 0.0005, weight_decay: 0.0001, workers: 2, seed: 0, frame_stride: 2,
        samples_per_epoch: 320, augment: true, min_label_confidence: 0.5}
