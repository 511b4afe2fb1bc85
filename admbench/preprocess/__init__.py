"""Raw datasets -> Zarr store.

`readers/`: one module (or package) per raw format behind a registry; `transforms/`: per-sensor conversions of
raw frames to stored arrays, shared by every format; `engine/`: where blocks of frames run (local processes or
Dask) and are written; `pipeline.run_preprocess` ties them together.
"""
