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

from headdriver.bayer import demosaic_rgb_code
from headdriver.interfaces import SensorInfo


CHROMA_WINDOW_PX = 5
"""Default side of the window a point's chromaticity is pooled over (docs/decisions/0009)."""


@dataclass(frozen=True)
class ColourImage:
    """One light's image in one camera: ``rgb`` (h, w, 3) uint16 demosaiced raw (R, G, B,
    dark offset included); ``saturated`` (h, w) bool, where a raw value the pixel's colour
    was interpolated from reached the sensor's maximum; ``window_mean`` (h, w, 3) uint16,
    the mean of ``rgb`` over the chroma window around each pixel (rounded to a DN: 0.3 DN
    RMS, well under the shot noise of a window's mean), or None (no pooling);
    ``window_saturated`` (h, w) bool, where the window's mean touched a saturated raw value
    (there the pixel's own chromaticity is used), None without pooling."""

    rgb: np.ndarray
    saturated: np.ndarray
    window_mean: np.ndarray | None = None
    window_saturated: np.ndarray | None = None


def demosaiced(raw: np.ndarray, info: SensorInfo, chroma_window_px: int = 1) -> ColourImage:
    """The raw Bayer frame ``raw`` (h, w) uint16 demosaiced to RGB, with its saturation.

    ``chroma_window_px`` (odd, >= 1): with more than 1, also the window mean that
    :func:`rgb_at` takes the chromaticity from, and where that window touched saturation.
    """
    if info.bayer_pattern == "none":
        raise ValueError(f"camera {info.serial} reports no Bayer pattern: it has no colour to measure")
    if chroma_window_px < 1 or chroma_window_px % 2 == 0:
        raise ValueError(f"chroma_window_px must be an odd number >= 1, got {chroma_window_px}")
    rgb = cv2.cvtColor(np.ascontiguousarray(raw, dtype=np.uint16), demosaic_rgb_code(info.bayer_pattern))
    full = (raw >= (1 << info.bit_depth) - 1).astype(np.uint8)
    saturated = cv2.dilate(full, np.ones((3, 3), np.uint8)).astype(bool)  # demosaicing's 3 x 3
    if chroma_window_px == 1:
        return ColourImage(rgb, saturated)
    reach = 3 + chroma_window_px - 1  # widened by the window
    window = (chroma_window_px, chroma_window_px)
    return ColourImage(rgb, saturated, cv2.boxFilter(rgb, cv2.CV_16U, window, borderType=cv2.BORDER_REFLECT),
                       cv2.dilate(full, np.ones((reach, reach), np.uint8)).astype(bool))


def rgb_at(image: ColourImage, ambient: ColourImage, pixels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Camera RGB (n, 3) float64 in DN of the light alone (its image minus the ambient
    frame) at ``pixels`` (n, 2) integer (x, y), and (n,) bool where the pixel saturated.

    With window means (both images demosaiced with the same ``chroma_window_px``), green
    stays the pixel's own and red and blue follow the window's R/G and B/G of the light
    alone: lightness at the pixel, chromaticity pooled (a camera pixel's own R, G and B
    carry about 1 % shot noise each, about 2 units of a* and b*). NaN where the window's
    green is not positive; the pixel's own where either window touched saturation.
    """
    x, y = pixels[:, 0].astype(np.intp), pixels[:, 1].astype(np.intp)
    rgb = image.rgb[y, x].astype(np.float64) - ambient.rgb[y, x].astype(np.float64)
    saturated = image.saturated[y, x] | ambient.saturated[y, x]
    if image.window_mean is None and ambient.window_mean is None:
        return rgb, saturated
    if image.window_mean is None or ambient.window_mean is None or image.window_mean.shape != ambient.window_mean.shape:
        raise ValueError("an image and its ambient frame must be demosaiced with the same chroma_window_px")
    mean = image.window_mean[y, x].astype(np.float64) - ambient.window_mean[y, x].astype(np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = np.where(mean[:, 1] > 0, rgb[:, 1] / mean[:, 1], np.nan)
    pooled = mean * scale[:, None]
    pooled[:, 1] = rgb[:, 1]
    own = _window_saturated(image, y, x) | _window_saturated(ambient, y, x)
    pooled[own] = rgb[own]
    return pooled, saturated


def _window_saturated(image: ColourImage, y: np.ndarray, x: np.ndarray) -> np.ndarray:
    return np.zeros(len(y), bool) if image.window_saturated is None else image.window_saturated[y, x]


@dataclass(frozen=True)
class ExposureStack:
    """One light's images in one camera at several exposures, each with the ambient frame
    of its exposure: ``images`` and ``ambients`` (e,) :class:`ColourImage`, ``exposures_ms``
    (e,) shortest first. Values are given in DN at the shortest (the reference) exposure."""

    images: tuple[ColourImage, ...]
    ambients: tuple[ColourImage, ...]
    exposures_ms: tuple[float, ...]

    def __post_init__(self) -> None:
        if not len(self.images) == len(self.ambients) == len(self.exposures_ms) > 0:
            raise ValueError("an exposure stack needs one image and one ambient frame per exposure")
        if list(self.exposures_ms) != sorted(set(self.exposures_ms)):
            raise ValueError(f"exposures must be distinct and shortest first, got {self.exposures_ms}")

    def rgb_at(self, pixels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Camera RGB (n, 3) float64 of the light alone at ``pixels`` (n, 2) integer (x, y),
        in DN at the reference exposure, from the longest exposure that did not saturate at
        each pixel (see :func:`rgb_at`); and (n,) bool where every exposure saturated."""
        rgb = np.zeros((len(pixels), 3))
        left = np.ones(len(pixels), dtype=bool)
        for image, ambient, exposure in reversed(list(zip(self.images, self.ambients, self.exposures_ms))):
            values, saturated = rgb_at(image, ambient, pixels)
            take = left & ~saturated
            rgb[take] = values[take] * (self.exposures_ms[0] / exposure)
            left &= saturated
        return rgb, left
