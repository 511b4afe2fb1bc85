# ADM-Fusion as in the paper: four sensors (RLVIO), its equations (Eq. 2-4, 7, 8-9), ResNet-34 image encoder.
config_version: 1
model:
  sensors: [radar, lidar, rgb, imu]   # or a set name: LO, VO, LIO, VIO, LVIO, RLVIO
  d_model: 256
  heads: 8
  dropout: 0.1
  imu_hidden: 256
  resnet_depth: 34
  resnet_weights: null                # path to a torchvision ImageNet .pth; null = random init (logged)
  resnet_width: 64                    # torchvision ResNet-34 (ImageNet weight files fit)
  lidar_channels: [32, 64, 128]
  lidar_motion_channels: [256, 256]
  radar_channels: [64, 96, 128]
  radar_blocks: 2
  temporal: mamba                     # mamba | gru  (Table V: pre-Mamba vs pre-GRU)
  temporal_layers: 1
  mamba_d_state: 16
  mamba_expand: 2
  mamba_fused: auto                   # auto: mamba_ssm CUDA kernel when importable and on CUDA; off: pure PyTorch
  router_translation: attention       # attention | nn | nn_attention | feature_attention | uncertainty | gat
  router_rotation: attention
  expert_hidden: 1024
  router_hidden: 128
  post_gru: false                     # Table V: post-fusion GRU
  ffn_hidden: 1024
  head_hidden: 256
  # the paper's own equations (docs/model.md, "The paper vs admbench"; tiny.yaml keeps admbench's forms)
  router_residual: false              # logits MLP(MHA(X)), Eq. 2-4 (true: MLP(x + MHA(X)))
  temporal_block: attention           # MHA(z), Eq. 7 (transformer: pre-norm encoder layer with FFN)
  cross_task_residual: false          # h = CrossAttn(q, kv, kv), Eq. 8-9 (true: q + MHA(LN(q), LN(kv)))
  head_init_scale: 1.0                # PyTorch's init of the heads, the paper states none (0.01: near-zero start)
  translation_unit: 1.0              # heads predict motion / unit (metres, radians); see models/config.py
  rotation_unit: 1.0
loss:
  lambda_bal: 0.1
  balance: true                       # Table V: balance loss on/off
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
  keep_last: 5                       # newest epoch checkpoints kept (plus best, latest); null = all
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
