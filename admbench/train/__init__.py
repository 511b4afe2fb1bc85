"""Training ADM-Fusion on admbench stores: the trainer, validation, run folders and seed sets (the model's
windows are `admbench.windows`, its checkpoints `admbench.checkpoints`, prediction `admbench.predict`)."""
