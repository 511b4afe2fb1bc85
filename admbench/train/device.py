"""Device placement for training; the rules live in `admbench.device` (the model uses them too)."""

from admbench.device import auto_device, batch_to_device, model_device, resolve_device, to_model_batch  # noqa: F401
