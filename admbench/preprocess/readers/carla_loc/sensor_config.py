"""What a town's sensor_config.yaml says: the sensor extrinsics (right-handed 4x4) and the camera size.

The file is optional; an entry in a form the reader does not know is reported as a warning, never guessed.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from admbench.errors import InputError
from admbench.preprocess.readers.carla_loc.conventions import carla_poses_to_right_handed
from admbench.yaml_io import load_yaml


def read_sensor_config(root: Path, town: str) -> tuple[Any, Path]:
    """The parsed ``<root>/<town>/sensor_config.yaml`` (None where there is none) and its path."""
    path = root / town / "sensor_config.yaml"
    return (load_yaml(path.read_bytes(), str(path), error=InputError) if path.is_file() else None), path


def camera_size(config: Any) -> tuple[int, int] | None:
    """(width, height) of the camera in sensor_config.yaml (``camera: {width, height}``), if it says."""
    cam = config.get("camera") if isinstance(config, dict) else None
    w, h = (cam.get("width"), cam.get("height")) if isinstance(cam, dict) else (None, None)
    ok = all(isinstance(v, int) and not isinstance(v, bool) and v > 0 for v in (w, h))
    return (w, h) if ok else None


def sensor_extrinsics(config: dict[str, Any] | None, path: Path, warnings: list[str]) -> dict[str, Any]:
    """Sensor poses in the vehicle frame from sensor_config.yaml, converted to right-handed 4x4.

    Each ``extrinsics.<sensor>`` is a carla.Transform in CARLA convention (m, deg), written either
    ``{x, y, z, roll, pitch, yaw}`` or ``{location: [x, y, z], rotation: [pitch, yaw, roll]}``; plain
    numbers are kept as they are; an entry in another form is reported, not guessed.
    """
    out: dict[str, Any] = {}
    ext = (config or {}).get("extrinsics") if isinstance(config, dict) else None
    if ext is None:
        return out
    if not isinstance(ext, dict):
        warnings.append(f"{path}: 'extrinsics' is a {type(ext).__name__}, not a mapping; extrinsics not stored")
        return out
    for name, e in ext.items():
        if isinstance(e, (int, float)) and not isinstance(e, bool):
            out[name] = float(e)
            continue
        try:
            if isinstance(e, dict) and "location" in e:
                loc = [float(e["location"][i]) for i in range(3)]
                rot = [float(e["rotation"][i]) for i in range(3)]
            else:
                loc = [float(e[k]) for k in ("x", "y", "z")]
                rot = [float(e.get(k, 0.0)) for k in ("pitch", "yaw", "roll")]
        except (KeyError, TypeError, IndexError, ValueError, AttributeError):
            warnings.append(f"{path}: extrinsics.{name} is neither {{x, y, z, roll, pitch, yaw}} nor "
                            "{location: [x, y, z], rotation: [pitch, yaw, roll]}; not stored")
            continue
        out[f"T_body_{name}"] = carla_poses_to_right_handed(np.array([loc]), np.array([rot]))[0].tolist()
    return out
