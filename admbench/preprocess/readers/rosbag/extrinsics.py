"""The bag reader's extrinsics file: a YAML of T_body_lidar, T_body_imu, T_body_camera, each a 4x4 matrix.

A bag carries no calibration the reader can trust, so the sensor poses come from this file or not at all.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from admbench.errors import InputError
from admbench.yaml_io import load_yaml

_EXTRINSIC_KEYS = ("T_body_lidar", "T_body_imu", "T_body_camera")


def read_extrinsics(path: Path | None) -> dict[str, list]:
    """The extrinsics YAML: any of T_body_lidar, T_body_imu, T_body_camera as 4x4 nested lists."""
    if path is None:
        return {}
    path = Path(path)
    if not path.is_file():
        raise InputError("extrinsics file not found", path=path)
    data = load_yaml(path.read_bytes(), str(path), error=InputError) or {}
    out = {}
    for key, value in data.items() if isinstance(data, dict) else []:
        if key not in _EXTRINSIC_KEYS:
            raise InputError(f"unknown key {key!r}; known: {', '.join(_EXTRINSIC_KEYS)}", path=path)
        m = np.asarray(value, dtype=np.float64) if isinstance(value, list) else None
        if m is None or m.shape != (4, 4) or not np.allclose(m[3], [0, 0, 0, 1]):
            raise InputError(f"{key} must be a 4x4 matrix with last row 0 0 0 1", path=path)
        out[key] = m.tolist()
    if not isinstance(data, dict):
        raise InputError("expected a mapping of T_body_* matrices", path=path)
    return out
