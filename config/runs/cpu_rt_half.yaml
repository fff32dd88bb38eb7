# The shipped model's long-lived run since stop 35 (cad-train run cpu_rt_half): cpu_rt_worlds's
# network with nothing at full resolution (stem: half, docs/cpu_realtime.md), which holds the speed
# targets on an AVX2 CPU in float32 where cpu_rt_worlds's missed them by 40-110%. Its stages below
# half resolution have cpu_rt_worlds's shapes and start from that run's running average
# (warm_start); the stem and the head are new. Worlds are drawn anew for every short sequence
# (cad_train/sim/draw.py); the loss schedule counts epochs of 2,400 samples seen (v2's training set).
preset:
  name: cpu-rt-half
  grid: {radius: 15.0, num_radial: 128, num_directions: 384, z_min: -3.0, z_max: 3.0, min_radius: 0.0}
  model: {arch: cpu, num_history: 4, fusion: sam, head: cadloss, pillar_channels: 8, pillar_hidden: 16,
          embed_channels: 8, unet_channels: 16, use_intensity: false, stem: half, deep_channels: [32, 64, 128],
          deep_blocks: [1, 2, 2], ray_context: true}
  loss: {alpha: 1.0, beta: 0.01, sigma_g: 9.0, sigma_1: 1.0, mu_1: 4, sigma_2: 1.5, mu_2: 3,
         unlabeled_weight: 0.5, entropy_group: 8}
  train: {epochs: 1, batch_size: 8, lr: 0.002, weight_decay: 0.0001, workers: 0, seed: 0}
run_seed: 0
frames: [12, 20]
frame_stride: 2
pool: 384
start_pool: 32
epoch_samples: 2400
warmup_steps: 200
ema_decay: 0.999
# Amended at stop 48: the soup (cad-train run cpu_rt_half --candidate OUT --weights soup), the mean of
# the running average at every checkpoint from here on, weighed by samples. Single states swing by
# more than the scorecard's noise (stop 47: -17.3 to +6.0 units within 25,000 samples); the two
# shipped models were soups of three states, blended by hand. Kept in the state, it goes on across
# sessions.
soup_from: 753456
checkpoint_minutes: 10
val_worlds: 28
val_stride: 6
# A quarter of the drawn samples keep only 0-3 of their 4 history frames, the older slots repeating
# the oldest kept one, as the runtime fills them for its first clouds: without it cpu_rt_worlds
# scored 64% at a start against 87% further on, and saw through nearly everything on SemanticKITTI.
# Amended to 0.4 at stop 36 (from 0.25): validation at a start had flattened at 67-68% from 1.7 h
# to 2.8 h while the gates that are starts (SemanticKITTI's single frame, the labelled frames as a
# first frame) are the ones that regress; a draw keeps 0-3 frames, so 10% of samples are now starts.
history_repeat: 0.4
# ... and 15% of the worlds have an ego that waits: its history is the scene from where it stands
# (with the sensor's noise and whatever moves), which no world of cpu_rt_worlds had.
still_share: 0.15
# Amended at 2.2 h: the training worlds' recorded mounts are off by up to 3 degrees in roll and
# pitch and 0.15 m in height (uniform, per world), as the real scans' are (0.5-2.5 degrees, up to
# 0.2 m: tools/mount_error_check.py). Without it the 2.0 h model saw through every wall behind the
# SemanticKITTI frame's tilted sidewalks, and levelling that frame by hand cut its share of
# directions beyond the first object from 76% to 54% (docs/training.md).
mount_error_tilt_deg: 3.0
mount_error_height_m: 0.15
# Amended at stop 36 too: the training worlds' foliage (bushes, hedges, crowns) returns from inside
# the plant, each return deeper along its ray by an exponential depth whose mean is drawn per world
# up to 0.4 m (cad_train.sim.lidar, SensorEffects.foliage_depth_m), as real vegetation scatters a
# beam; cad-sim drew it as solid boxes, and the 2.0 h model read SemanticKITTI's vegetation as
# nothing at all (removing it changed nothing).
# Amended again at stop 37, to 1.2: SemanticKITTI's vegetation returns lie beyond the first one in
# their direction by an exponential depth of about 1 m (63% deeper than 0.5 m, 40% than 1 m, 13%
# than 2 m within 3 m of it), not 0.1-0.4 m.
foliage_depth_m: 1.2
# ... and lets beams through its gaps (stop 37): within 3 m behind the first vegetation return of a
# SemanticKITTI direction, a median 27% of the returns are ground (9-42%, quartiles). Each training
# world's foliage passes a share drawn up to 0.4 of the beams that meet it on to what lies behind.
foliage_gaps: 0.4
# And kerbs as real streets have them (stop 36): half the training streets' and parking lots'
# curbs are 0.04-0.11 m, either side of the 8 cm step (cad-sim draws 0.10-0.20 m; the labelled
# OS1-128 street's kerb is 7-10 cm, and the 2.0 h model crossed it in 90 of 384 directions), and
# street sidewalks rise away from the road by up to 5% (that street's: 4%).
low_curb_share: 0.5
sidewalk_cross_slope: 0.05
# And hedges (stop 37): cad-sim's front yards had a few bushes; on SemanticKITTI's frame vegetation is
# the first object in 111 of the 161 directions that have one. Each training street lines up to 60%
# of its sidewalks' outer edge with hedges and shrub beds, 0.6-2 m high, half of them bare for
# their lowest 0.1-0.35 m (cad_train.sim.scenarios, StreetParams.hedges).
hedges: 0.6
warm_start: cpu_rt_worlds
# Amended at stop 38: every family's path passed its drops side-on (the stair hall's beside the
# stairwell), and no robot world had its LiDAR above 1.2 m. The 6.5 h candidate said free to the
# stairwell's landing from 7 m to 1 m before its edge (cad_train.nav.blind_zone), and past the
# curb of a street seen from a 1.8-2.2 m mast (tests/test_shipped_model.py's mounts). Now 40% of the
# training worlds drive head-on at a border found by the exact truth (a drop where one is in reach,
# 6 in 10), ending 0.3-7 m before it (cad_train.sim.approach); 30% of the robot worlds carry their
# LiDAR 1.2-2.2 m up.
head_on: 0.4
tall_mounts: 0.4
# 14,000 samples later the stairwell was found from 7, 5 and 4 m (60-74% of the forward directions
# within 0.5 m) but not from 3 m in, inside the VLP-16's blind ring, where cad_train.nav.blind_zone
# puts a still robot. A still robot before a border was 15% of 40% of the worlds; a third of the
# head-on worlds now wait there (amended at stop 38 too).
head_on_still: 0.3
# Amended at stop 39: a robot whose LiDAR sits on a 2.2 m mast was drawn as the UGV profile's 1 m
# tall, so a canopy 0.1 m above its LiDAR was "free" in its truth. On the mount test's street the
# 8.9 h candidate stopped under such a canopy (the forward sector at 1.1 m; cutting the canopy's
# points raised the row from 32% to 50%), and so would a real robot of that height. The tall-mount
# robots are now as tall as their mast (VehicleProfile.mast_height: the LiDAR + 0.1 m), as the
# mount test's truth is. And a tenth more robot worlds are tall: at 0.3 the 1.8 m row rose from
# 59% to 76% in 36,000 samples, the 2.2 m row (the curb seen from there) from 27% to 32%.
tall_mounts_mast: true
# Amended at stop 40 (335,000 samples): the tall-mount row the ship waits on is a robot on a 2.2 m
# mast on a sidewalk, the kerb 2 m beside it inside its blind ring. At 11.3 h that row read 58.2%
# (the shipped model 74.5%), up from 52.9% in 16,000 samples; 1.5% of the drawn worlds were such
# robots. A quarter of the tall-mount robot worlds are now redrawn as streets with the robot on the
# sidewalk (same seed, sensor and mast): 7.4% of the worlds (cad_train.training.long_run.stream).
tall_mount_streets: 0.25
# Amended at stop 41 (374,040 samples): benchmark v2's worst sensor is the VLS-128 street, whose car
# is a van: a flat roof 2.7 m ahead of and 0.35 m below the sensor hides the road out to 15 m. The
# 12.8 h candidate crossed its kerbs there (35.0% of the observable directions; the shipped model
# 45.8%, a height band 51.7%): with no road in view it took the sidewalk for the ground. Every
# training car had a short roof and a hood below it, seeing the road from 3-10 m. Three in ten of
# the car worlds with a body now have a van's flat roof (cad_train.sim.draw.van_body, its own random
# stream): 8.9% of the next 3,000 worlds.
van_bodies: 0.3
# Amended at stop 42 (430,536 samples): every training LiDAR sat within 5 degrees of level
# (cad_train.sim.randomise), and robots often pitch theirs down to see the ground near them. A
# VLP-16 0.8 m up pitched 15 degrees down (config/adapt_auto_tilt_vlp16.yaml, streets and parking
# lots, the recorded mount giving the tilt): the shipped model of stop 41 read 63.3% of its test
# directions. 15% of the robot worlds now pitch their LiDAR 6-20 degrees down, the recorded mount
# saying so (cad_train.training.long_run.stream, its own random stream): 9.4% of the next 3,000 worlds.
# From 432,520 samples (a restart) their bodies stay level with the robot (SensorEffects.body_level).
tilted_mounts: 0.15
# Amended at stop 42 too (431,472 samples): a tall mount lifted the robot's drawn body with its LiDAR,
# the body's top staying 0.06-0.3 m below the sensor: a column 1.2-2.2 m tall whose top hid the
# ground beside the robot out to a median 3.1 m (1.5-6.6 m, 10th-90th percentile), in 18% of the
# worlds. A mast robot carries its LiDAR on a thin mast above a low body: the body now keeps its
# top's drawn height above the ground (cad_train.training.long_run.stream).
tall_mount_bodies_stay: true
# Amended at stop 44 (497,104 samples): cad-sim's grass pulled a return back along its beam by the
# blade's rise over the beam's slope, wherever the beam ended on grass: a beam ending on the grassy
# far wall of a trail's ditch came back from a 'blade' floating over the ditch at the bank's height,
# so the ditch looked like ground beyond its edge (the labeller read 28% of the VLP-16 trail's ditch
# directions). A blade now stands on the ground below it (SensorEffects.grass_on_its_ground): 4.4% of
# a trail's returns move, no other family has grass. The benchmark sets keep their bytes (off there).
grass_on_its_ground: true
# Amended at stop 45: a VLP-16 robot 0.8 m up drove into a boom barrier's 7 cm bar in 4 of cad-nav's 20
# sidewalk runs and stuck behind half of one in 2 more (the shipped model of stop 41; docs/navigation.md).
# Faced head-on from 2 m the bar shows in one ring, ground beneath and beyond it, and every model read
# 14-33% of its directions (a table top 38-65%). The families stand such things beside their paths,
# and a street's barriers across sidewalks only tall-mount robots drive. A quarter of the robot worlds
# now have 1-3 barriers (bar across the way), tables, benches, chairs, bins, cones, bollards or signs
# dropped 0.6-6 m ahead of where their sequence ends, where the truth finds the way there drivable
# (cad_train.sim.path_objects, its own random stream).
path_objects: 0.25
# Amended at stop 45 too: cad-sim's people and cyclists kept their lanes whatever the ego did, and in
# 12% of the training worlds one came within reach of the ego (2% of all frames had one inside the
# robot: the truth ends every direction at 0 m there). Found by the labeller's check (docs/autolabel.md:
# 15 of the VLP-16 corridor's 40 frames). They now cross the ego's path before or after it
# (SensorEffects.walkers_keep_clear, cad_train.sim.walkers; draws nothing).
walkers_keep_clear: true
# Amended at stop 49: cad-sim set an object over a void at height 0, so people whose lane crossed the
# stair hall's open stairwell sides (or a park's pond) walked on air, and the hall's side walls hung
# at floor level over the gallery. Found by the labeller's check (docs/autolabel.md: a walker's feet
# read as ground beside the stairs). People now keep to the stretch of their lane with ground under
# it, and a wall that runs on over a void goes down into it (SensorEffects.objects_on_the_ground,
# cad_train.sim.grounded; draws nothing).
objects_on_the_ground: true
