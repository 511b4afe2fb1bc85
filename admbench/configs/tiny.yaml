# A small ADM-Fusion that trains on CPU in minutes on reduced-resolution stores
# (e.g. lidar 32x256, rgb 64x192, radar 64x64). Change sensors with model.sensors=LVIO (or a list).
config_version: 1
model:
  sensors: [lidar, imu]               # LIO; also LO, VO, VIO, LVIO, RLVIO or any list of radar, lidar, rgb, imu
  d_model: 32
  heads: 2
  dropout: 0.0
  imu_hidden: 32
  resnet_depth: 18
  resnet_weights: null
  resnet_width: 16                    # a narrow ResNet-18 for CPU; 64 = torchvision's (weight files fit only it)
  lidar_channels: [8, 16, 16]
  lidar_motion_channels: [32, 32]
  radar_channels: [8, 16, 16]
  radar_blocks: 1
  temporal: mamba
  temporal_layers: 1
  mamba_d_state: 8
  mamba_expand: 2
  mamba_fused: auto
  router_translation: attention
  router_rotation: attention
  expert_hidden: 64
  router_hidden: 32
  post_gru: false
  ffn_hidden: 64
  head_hidden: 32
  # admbench's forms, not the paper's (paper.yaml has those): chosen to train better at this size -- the
  # router's residual lets it single out one sensor, the near-zero head start keeps F2G off the geodesic's
  # antipode -- and the forms the demo's figures were measured with (docs/model.md, "The paper vs admbench")
  router_residual: true               # logits MLP(x + MHA(X)); false: MLP(MHA(X)), paper Eq. 2-4
  temporal_block: transformer         # pre-norm encoder layer with FFN; attention: MHA(z), paper Eq. 7
  cross_task_residual: true           # q + MHA(LN(q), LN(kv)); false: CrossAttn(q, kv, kv), paper Eq. 8-9
  head_init_scale: 0.01               # heads' output weights x 0.01, bias 0; 1.0: PyTorch's init (paper)
  translation_unit: 1.0              # heads predict motion / unit (metres, radians); see models/config.py
  rotation_unit: 0.01                 # a car turns ~0.01 rad per 10 Hz frame: Euler head at the scale of metres
loss:
  lambda_bal: 0.1
  balance: true
  huber_delta: 1.0
  s_t_init: 0.0
  s_r_init: 0.0
train:
  optimizer: adamw                    # adamw | sgd (with momentum)
  lr: 0.001
  momentum: 0.9                       # sgd only
  batch_size: 4                       # global batch, split over DDP processes
  window: 10
  stride: 1
  epochs: 50
  weight_decay: 0.01
  grad_clip: null                     # max gradient norm, null = off
  seed: 0                             # model init, sample order and augmentation
  num_workers: 0                      # DataLoader worker processes (persistent, with prefetch)
  prefetch_factor: 2                  # batches each worker keeps ready
  cache_mb: 2048                      # store arrays kept in memory after their first read (0: read from disk)
  device: auto                        # auto (cuda when available, else cpu), cpu, cuda, cuda:1, ...
  precision: fp32                     # fp32 | bf16 | fp16 (autocast; fp16 adds a gradient scaler)
  compile: false                      # torch.compile the model for training
  schedule: constant                  # constant | cosine | step, updated every step
  warmup_epochs: 0.0                  # linear warm-up over this many epochs
  min_lr: 0.0                         # cosine: lr at the last step
  step_epochs: 10.0                   # step: lr x step_gamma every step_epochs epochs
  step_gamma: 0.1
  best_metric: auto                   # auto: val/t_rel_percent, else val/ate_raw_m; or any metrics.jsonl key
  keep_last: null                    # newest epoch checkpoints kept (plus best, latest); null = all
  logger: tensorboard                 # tensorboard (RUN/tensorboard) | none
data:
  motion_frame: body                  # targets in one x-fwd/y-left/z-up body convention for every dataset; native = as stored
  augment:                            # seeded augmentation / degradation injection (robustness runs)
    imu_noise: 0.0                    # std of noise on normalised IMU samples
    sensor_dropout: 0.0               # per sensor, probability it is masked for a whole window (independently: several or all can go)
    lidar_max_range: null             # metres: empty LiDAR pixels beyond (fog-like), with ...
    lidar_attenuation_prob: 0.0       # ... this probability per window
    image_darken: 1.0                 # RGB intensity factor (night-like), with ...
    image_darken_prob: 0.0            # ... this probability per window
    degrade: []                       # SENSOR=KIND[:LEVEL] (admbench.train.degrade): fed but bad, one drawn ...
    degrade_prob: 0.0                 # ... per window with this probability
    mirror_prob: 0.0                  # reflect a window left-right (every turn reversed; exact for LiDAR, IMU, radar)
