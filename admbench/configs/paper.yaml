# ADM-Fusion as in the paper: four sensors (RLVIO, the default), its equations (Eq. 2-4, 7, 8-9), ResNet-34
# image encoder. Only what differs from the defaults is here: every key, its default, type and allowed values is
# declared in admbench/config/ (model.py, train.py, data.py). The paper's training: AdamW, lr 1e-3, batch 4,
# T = 10, 50 epochs -- the train: defaults.
config_version: 1
model:
  heads: 8
  dropout: 0.1
  imu_hidden: 256
  resnet_depth: 34                    # torchvision ResNet-34 (ImageNet weight files fit; model.resnet_weights)
  lidar_channels: [32, 64, 128]
  lidar_motion_channels: [256, 256]
  expert_hidden: 1024
  ffn_hidden: 1024
  head_hidden: 256
  # the paper's own equations (docs/model.md, "The paper vs admbench"; tiny.yaml keeps admbench's forms)
  router_residual: false              # logits MLP(MHA(X)), Eq. 2-4 (true: MLP(x + MHA(X)))
  temporal_block: attention           # MHA(z), Eq. 7 (transformer: pre-norm encoder layer with FFN)
  cross_task_residual: false          # h = CrossAttn(q, kv, kv), Eq. 8-9 (true: q + MHA(LN(q), LN(kv)))
  head_init_scale: 1.0                # PyTorch's init of the heads, the paper states none (0.01: near-zero start)
train:
  keep_last: 5                        # newest epoch checkpoints kept (plus best, latest); null = all
