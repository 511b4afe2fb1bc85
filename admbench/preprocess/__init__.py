"""Raw datasets -> Zarr store: one reader module per raw format behind a registry, shared transforms."""
