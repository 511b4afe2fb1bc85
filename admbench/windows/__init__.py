"""What the model is fed: windows of a store (inputs normalised, targets in the body axes, augmented when
training), the gyro prior, the left-right mirror and the motion frame they use, and the dataset a config
describes (`admbench.windows.from_config.make_dataset`). Training and prediction both read through it."""
