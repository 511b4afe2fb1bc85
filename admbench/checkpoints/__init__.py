"""A run's checkpoints: the files (safe to load, exact to resume), the `latest` / `best` pointers and an epoch's
file, and which checkpoints a run keeps. Training writes them; prediction, the benchmark and the tools load them."""
