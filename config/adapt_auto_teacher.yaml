# Adapting the shipped model with no hand labels, both ways at once (docs/training.md, "The studies of
# stop 42"): every batch half auto-labelled frames (cad-train autolabel; directions the labeller is
# unsure of do not count) and half the same frames unlabelled, trained on the borders a mean teacher
# is sure of from the second epoch on, as config/adapt.yaml does with hand labels. An epoch is 640
# draws, mirrored and turned.
#   cad-train autolabel run.bag --out data/auto/sequences/run
#   cad-train fit --config config/adapt_auto_teacher.yaml --init models/cad_cpu_sim.pt --data data/auto \
#       --unlabeled data/auto --out runs/adapt_auto_teacher
name: adapt-auto-teacher
grid: {radius: 15.0, num_radial: 128, num_directions: 384, z_min: -3.0, z_max: 3.0, min_radius: 0.0}
model: {arch: cpu, num_history: 4, fusion: sam, head: cadloss, pillar_channels: 8, pillar_hidden: 16,
        embed_channels: 8, unet_channels: 16, use_intensity: false, stem: half, deep_channels: [32, 64, 128],
        deep_blocks: [1, 2, 2], ray_context: true}
loss: {alpha: 1.0, beta: 0.01, sigma_g: 9.0, sigma_1: 1.5, mu_1: -20, sigma_2: 2.0, mu_2: -20,
       unlabeled_weight: 0.5, entropy_group: 8, unlabeled_mode: teacher, teacher_decay: 0.99, teacher_threshold: 0.7,
       teacher_start: 1}
train: {epochs: 4, batch_size: 4, lr: 0.0005, weight_decay: 0.0001, workers: 2, seed: 0, frame_stride: 2,
        labeled_share: 0.5, samples_per_epoch: 640, augment: true, min_label_confidence: 0.5}
