"""Bayer mosaics: which colour each pixel sees, and which OpenCV conversion code demosaics
which sensor layout. OpenCV's code names do not read as the pattern does (:func:`demosaic_code`).
"""

from __future__ import annotations

import cv2
import numpy as np

_TO_BGR = {
    "RGGB": cv2.COLOR_BayerBG2BGR,
    "BGGR": cv2.COLOR_BayerRG2BGR,
    "GRBG": cv2.COLOR_BayerGB2BGR,
    "GBRG": cv2.COLOR_BayerGR2BGR,
}
_TO_RGB = {
    "RGGB": cv2.COLOR_BayerBG2RGB,
    "BGGR": cv2.COLOR_BayerRG2RGB,
    "GRBG": cv2.COLOR_BayerGB2RGB,
    "GBRG": cv2.COLOR_BayerGR2RGB,
}


def demosaic_code(bayer_pattern: str) -> int:
    """The cv2.cvtColor code that turns a ``bayer_pattern`` mosaic into BGR.

    OpenCV names its Bayer codes after the second row's second and third pixels, not after the
    2x2 cell at pixel (0, 0): a sensor whose cell at (0, 0) is "RGGB" (what capture.json's
    ``bayer_pattern`` states) needs ``cv2.COLOR_BayerBG2BGR``. Using the code that reads the
    same as the pattern swaps red and blue without any error.
    """
    try:
        return _TO_BGR[bayer_pattern.upper()]
    except KeyError:
        raise ValueError(
            f"unknown Bayer pattern {bayer_pattern!r}; expected one of {', '.join(_TO_BGR)}"
        ) from None


def cell_channels(bayer_pattern: str) -> np.ndarray:
    """(2, 2) int64 colour (0 red, 1 green, 2 blue) at each parity of (y, x)."""
    if bayer_pattern.lower() == "none":
        raise ValueError("the camera reports no Bayer pattern: it has no colour to measure")
    demosaic_code(bayer_pattern)  # the same check and message
    return np.array(["RGB".index(c) for c in bayer_pattern.upper()], dtype=np.int64).reshape(2, 2)


def channel_of_pixels(bayer_pattern: str, shape: tuple[int, int]) -> np.ndarray:
    """(h, w) uint8 colour of every pixel: 0 red, 1 green, 2 blue."""
    cell = cell_channels(bayer_pattern).astype(np.uint8)
    return np.tile(cell, (-(-shape[0] // 2), -(-shape[1] // 2)))[: shape[0], : shape[1]]
