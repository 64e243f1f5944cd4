"""Colour images as camera RGB: demosaiced, dark offset and the room's ambient light removed.

A colour image is one raw Bayer frame under one light; the capture's ``ambient`` frame, at
the same exposure with every light off, holds the dark offset plus what the room's own light
adds. Bilinear demosaicing is linear, so demosaicing both and subtracting gives the light's
own contribution in DN per channel. A pixel is saturated when any raw value its demosaiced
colour was interpolated from (its 3 x 3 neighbourhood) reached the sensor's maximum.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from headdriver.bayer import demosaic_code
from headdriver.interfaces import SensorInfo


@dataclass(frozen=True)
class ColourImage:
    """One light's image in one camera: ``rgb`` (h, w, 3) uint16 demosaiced raw (R, G, B,
    dark offset included), ``saturated`` (h, w) bool."""

    rgb: np.ndarray
    saturated: np.ndarray


def demosaiced(raw: np.ndarray, info: SensorInfo) -> ColourImage:
    """The raw Bayer frame ``raw`` (h, w) uint16 demosaiced to RGB, with its saturation."""
    if info.bayer_pattern == "none":
        raise ValueError(f"camera {info.serial} reports no Bayer pattern: it has no colour to measure")
    bgr = cv2.cvtColor(np.ascontiguousarray(raw, dtype=np.uint16), demosaic_code(info.bayer_pattern))
    full = (raw >= (1 << info.bit_depth) - 1).astype(np.uint8)
    saturated = cv2.dilate(full, np.ones((3, 3), np.uint8)).astype(bool)
    return ColourImage(np.ascontiguousarray(bgr[..., ::-1]), saturated)


def rgb_at(image: ColourImage, ambient: ColourImage, pixels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Camera RGB (n, 3) float64 in DN of the light alone (its image minus the ambient
    frame) at ``pixels`` (n, 2) integer (x, y), and (n,) bool where the pixel saturated."""
    x, y = pixels[:, 0].astype(np.intp), pixels[:, 1].astype(np.intp)
    rgb = image.rgb[y, x].astype(np.float64) - ambient.rgb[y, x].astype(np.float64)
    return rgb, image.saturated[y, x] | ambient.saturated[y, x]
