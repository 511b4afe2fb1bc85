"""Training, checkpoints and prediction for ADM-Fusion on admbench stores."""
