# Adapting the shipped model to your robot (docs/training.md, "Adapt to your robot"): a few frames
# labelled with cad-label, many unlabelled ones (a folder or a bag), fine-tuned from the shipped
# model. The grid and network are the shipped model's (config/runs/cpu_rt_half.yaml, since stop 41;
# sigma_g scaled with its 128 radial bins, as that run's); half of every batch
# is labelled frames, drawn again and again (labeled_share), so 5 labelled frames among 500 still
# steer each step; unlabelled frames learn the borders a mean teacher (an average of the model's
# weights, starting as the shipped model) is sure of (unlabeled_mode teacher: the paper's entropy
# terms raised the MAE here, docs/results.md), from the second epoch on (teacher_start: the first
# epoch's labels shape the teacher before it teaches). An epoch is 640 draws, whatever the data's size.
#   cad-train fit --config config/adapt.yaml --init models/cad_cpu_sim.pt --data LABELLED --unlabeled BAG_OR_FOLDER --out runs/adapt
name: adapt
grid: {radius: 15.0, num_radial: 128, num_directions: 384, z_min: -3.0, z_max: 3.0, min_radius: 0.0}
model: {arch: cpu, num_history: 4, fusion: sam, head: cadloss, pillar_channels: 8, pillar_hidden: 16,
        embed_channels: 8, unet_channels: 16, use_intensity: false, stem: half, deep_channels: [32, 64, 128],
        deep_blocks: [1, 2, 2], ray_context: true}
loss: {alpha: 1.0, beta: 0.01, sigma_g: 9.0, sigma_1: 1.5, mu_1: -20, sigma_2: 2.0, mu_2: -20,
       unlabeled_weight: 0.5, entropy_group: 8, unlabeled_mode: teacher, teacher_decay: 0.99, teacher_threshold: 0.7,
       teacher_start: 1}
train: {epochs: 4, batch_size: 4, lr: 0.0005, weight_decay: 0.0001, workers: 2, seed: 0, frame_stride: 2,
        labeled_share: 0.5, samples_per_epoch: 640, augment: true}
