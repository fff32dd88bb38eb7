# An ablation of the shipped model's branch (stop 54): cpu_rt_half_ft_stepkerbs with a quarter of its
# head-on worlds (head_on 0.1, not 0.4): the same worlds otherwise. Every branch from the shipped
# soup stops short on v2's VLS-128 street, inside the road its van's roof hides (45-79% of its
# observable directions other than free end early, the shipped model's 39%: tools/border_errors.py).
# That road is the one returnless region of the training worlds that is drivable; the head-on
# worlds drive at a border, a drop or a void where the world has one, in 40% of the worlds. Fewer of
# them ask whether they teach the model to stop where nothing returns (docs/training.md, stop 54).
# An ablation of the shipped model's branch (stop 54): cpu_rt_half_ft_kerbs with its low kerbs only
# above the robot's 8 cm step (0.085-0.11 m, not 0.04-0.11): the same worlds otherwise. The kerbs
# branch pulled the border beyond the first object on SemanticKITTI (8.7% at 24,624 samples, the
# plain branch 1.2%) by crossing its 3.7 cm kerb onto the terrain behind; its low kerbs held v2's
# VLS-128 street better than none. Kerbs that always block ask whether the blocking ones are what
# holds that street, without teaching the model to cross low kerbs (docs/training.md, stop 54).
# An ablation of the shipped model's branch (stop 53): cpu_rt_half_ft_plain with stop 36's low
# kerbs put back (half the streets' and parking lots' kerbs 0.04-0.11 m high) and its sidewalks
# still level. Of the two street amendments kept in cpu_rt_half_ft_nofoliage, one pulled the border
# beyond the first object on SemanticKITTI (6.2-9.3% there, against the plain branch's 0.0-4.3%),
# and the kerbs are the one that held v2's VLS-128 street with its kerbs (43.9%, against the plain
# branch's 25-33%). This branch splits the low kerbs from the sloped sidewalks (docs/training.md,
# stop 53).
# An ablation of the shipped model's branch (stop 51): cpu_rt_half_ft with the stream's street and
# foliage amendments of stops 36-37 undone at once: foliage returns 0.4 m deep at most (stop 36's
# first value, not 1.2), no foliage gaps, no low kerbs, level sidewalks and no hedges. The same worlds
# otherwise (each amendment draws from its own stream). The branch (and its ablation without the
# gaps, cpu_rt_half_ft_nogaps) read more and more beyond the first object on SemanticKITTI as it
# trained, over a low kerb and on through the plants behind it. Undoing the five together asks
# whether any of them is the pull, in one branch instead of five (docs/training.md, stop 51).
# A branch of the shipped model (stop 50): cpu_rt_half's network and stream with every amendment
# up to stop 49, starting from models/cad_cpu_sim.pt's weights (the soup of cpu_rt_half's states at
# 555,016, 578,472 and 624,344 samples) at a quarter of the run's rate. cpu_rt_half's validation has
# read 89.8-91.0% since 650,000 samples, and no state after 624,344 has held the shipped soup's v1
# or its stairwell corner while the amendments since (the VLS-128's van, barriers on the way, the
# mounts, objects on the ground) gained on their own gates (docs/training.md, stops 48-49). The
# branch is meant to take those gains from the soup's point rather than from the run's, and be
# blended back with the shipped model (`cad-train blend`) before the screen and the scorecard.
# Its worlds are ones cpu_rt_half never drew (first_world), its validation worlds are the run's, and
# its loss schedule goes on from where the shipped states were (schedule_from).
preset:
  name: cpu-rt-half
  grid: {radius: 15.0, num_radial: 128, num_directions: 384, z_min: -3.0, z_max: 3.0, min_radius: 0.0}
  model: {arch: cpu, num_history: 4, fusion: sam, head: cadloss, pillar_channels: 8, pillar_hidden: 16,
          embed_channels: 8, unet_channels: 16, use_intensity: false, stem: half, deep_channels: [32, 64, 128],
          deep_blocks: [1, 2, 2], ray_context: true}
  loss: {alpha: 1.0, beta: 0.01, sigma_g: 9.0, sigma_1: 1.0, mu_1: 4, sigma_2: 1.5, mu_2: 3,
         unlabeled_weight: 0.5, entropy_group: 8}
  train: {epochs: 1, batch_size: 8, lr: 0.0005, weight_decay: 0.0001, workers: 0, seed: 0}
warm_start: models/cad_cpu_sim.pt
first_world: 1000000
schedule_from: 624344
run_seed: 0
frames: [12, 20]
frame_stride: 2
pool: 384
start_pool: 32
epoch_samples: 2400
warmup_steps: 200
ema_decay: 0.999
soup_from: 16000
checkpoint_minutes: 10
val_worlds: 28
val_stride: 6
history_repeat: 0.4
still_share: 0.15
mount_error_tilt_deg: 3.0
mount_error_height_m: 0.15
foliage_depth_m: 0.4
foliage_gaps: 0.0
low_curb_share: 0.5
low_curb_heights_m: [0.085, 0.11]
sidewalk_cross_slope: 0.0
hedges: 0.0
head_on: 0.1
head_on_still: 0.3
tall_mounts: 0.4
tall_mounts_mast: true
tall_mount_streets: 0.25
tall_mount_bodies_stay: true
van_bodies: 0.3
tilted_mounts: 0.15
grass_on_its_ground: true
walkers_keep_clear: true
objects_on_the_ground: true
path_objects: 0.25
# And from its start (stop 50): no static object stands where the ego drives. cad-sim's stair hall
# put a bench, a column or a shelf on the ego's path in 7 of 300 drawn training worlds, and the canal
# a bollard in the labeller's check; the truth ended every direction at 0 m there
# (SensorEffects.objects_off_the_path, cad_train.sim.path_objects.clear_the_way; draws nothing).
objects_off_the_path: true
