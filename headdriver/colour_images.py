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


def light_only(image: ColourImage, ambient: ColourImage, chroma_window_px: int = 1) -> ColourImage:
    """The light's own camera RGB: ``image`` minus ``ambient``, (h, w, 3) float32 DN, with
    each pixel's chromaticity (R/G and B/G) taken from the mean over the
    ``chroma_window_px`` x ``chroma_window_px`` window around it and its green kept as is.

    Lightness stays at the pixel; only the ratios between channels are pooled, the way
    chroma is sampled coarser than luma in colour imaging: a camera pixel's own R, G and B
    carry about 1 % shot noise each, which is about 2 units of a* and b*. A pixel is
    saturated where any pixel of its window is. ``chroma_window_px`` 1: no pooling. A
    pixel whose window's mean green is not positive gets NaN.
    """
    if chroma_window_px < 1 or chroma_window_px % 2 == 0:
        raise ValueError(f"chroma_window_px must be an odd number >= 1, got {chroma_window_px}")
    rgb = image.rgb.astype(np.float32) - ambient.rgb.astype(np.float32)
    saturated = image.saturated | ambient.saturated
    if chroma_window_px == 1:
        return ColourImage(rgb, saturated)
    kernel = (chroma_window_px, chroma_window_px)
    mean = cv2.boxFilter(rgb, cv2.CV_32F, kernel, borderType=cv2.BORDER_REFLECT)
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = np.where(mean[..., 1] > 0, rgb[..., 1] / mean[..., 1], np.nan).astype(np.float32)
    mean *= scale[..., None]
    mean[..., 1] = rgb[..., 1]
    wide = cv2.dilate(saturated.astype(np.uint8), np.ones(kernel, np.uint8)).astype(bool)
    return ColourImage(mean, wide)
