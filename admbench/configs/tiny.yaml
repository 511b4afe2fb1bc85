# A small ADM-Fusion that trains on CPU in minutes on reduced-resolution stores
# (e.g. lidar 32x256, rgb 64x192, radar 64x64). Change sensors with model.sensors=LVIO (or a list).
# Only what differs from the defaults is here: every key, its default, type and allowed values is declared in
# admbench/config/ (model.py, train.py, data.py); `admbench train tiny` records the complete config in RUN/config.yaml.
config_version: 1
model:
  sensors: [lidar, imu]               # LIO; also LO, VO, VIO, LVIO, RLVIO or any list of radar, lidar, rgb, imu
  d_model: 32
  heads: 2
  imu_hidden: 32
  resnet_width: 16                    # a narrow ResNet-18 for CPU; 64 = torchvision's (weight files fit only it)
  lidar_channels: [8, 16, 16]
  lidar_motion_channels: [32, 32]
  radar_channels: [8, 16, 16]
  radar_blocks: 1
  mamba_d_state: 8
  expert_hidden: 64
  router_hidden: 32
  ffn_hidden: 64
  head_hidden: 32
  # admbench's forms, not the paper's (paper.yaml has those), are the defaults and kept here: chosen to train
  # better at this size -- the router's residual lets it single out one sensor, the near-zero head start keeps
  # F2G off the geodesic's antipode -- and the forms the demo's figures were measured with (docs/model.md,
  # "The paper vs admbench")
  rotation_unit: 0.01                 # a car turns ~0.01 rad per 10 Hz frame: Euler head at the scale of metres
  # a physics prior, admbench's not the paper's: the rotation head corrects the step's integrated gyro rotation
  # (admbench.windows.gyro_prior). Measured on the demo (seed 0): held-out r_rel 11.2 -> 0.23 deg/100 m, the gyro's
  # own floor 0.22; t_rel 12.0 -> 7.6 % (docs/model.md, "What the model learns")
  imu_prior: gyro
  # a geometric prior, admbench's not the paper's: the translation head corrects the translation that aligning the
  # step's two LiDAR scans gives (admbench.windows.scan_alignment). Measured on the demo: held-out t_rel 2.8-14.6 %
  # without it, 0.16-0.22 % with it over 6 runs (the alignment alone 0.17 %; docs/model.md, "What the model learns")
  lidar_prior: scan
