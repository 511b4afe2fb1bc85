"""Camera image -> resized (3, h, w) uint8 RGB (DESIGN §3)."""

from __future__ import annotations

from typing import Any

import cv2
import numpy as np

from admbench.config.fields import section_defaults
from admbench.config.preprocess import RgbParams
from admbench.preprocess.transforms import OutputSpec, SensorTransform, register_transform
from admbench.store.schema import SENSOR_DATA

#: Default stored size (`RgbParams`): KITTI's 1241x376 halved, rounded to multiples of 32 (CNN-friendly).
DEFAULTS: dict[str, Any] = section_defaults(RgbParams)


def resize_rgb(image: np.ndarray, height: int, width: int) -> np.ndarray:
    """(H, W, 3) uint8 RGB -> (3, height, width) uint8, area interpolation (no aliasing when shrinking)."""
    if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
        raise ValueError(f"expected an (H, W, 3) uint8 image, got {image.shape} {image.dtype}")
    shrink = height <= image.shape[0] and width <= image.shape[1]
    out = cv2.resize(image, (width, height), interpolation=cv2.INTER_AREA if shrink else cv2.INTER_LINEAR)
    return np.ascontiguousarray(out.transpose(2, 0, 1))


def _apply(image: np.ndarray, params: dict[str, Any]) -> tuple[dict[str, np.ndarray], dict[str, float]]:
    return {"rgb": resize_rgb(image, params["height"], params["width"])}, {}


def _validate(params: dict[str, Any]) -> None:
    RgbParams(height=params["height"], width=params["width"]).check()


register_transform(SensorTransform(
    stream="rgb", field="rgb", apply=_apply, defaults=DEFAULTS, validate=_validate,
    outputs=(OutputSpec("rgb", SENSOR_DATA["rgb"].shape, SENSOR_DATA["rgb"].dtype, image=True,
                        stats_mask=lambda img: np.ones(img.shape[1:], dtype=bool)),)))
