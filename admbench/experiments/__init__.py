"""Controlled experiments built from the pipeline's stages (train, predict, eval)."""
