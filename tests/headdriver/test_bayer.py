"""Demosaicing picks OpenCV's code by the capture's stated layout; red stays red."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from headdriver.bayer import channel_of_pixels, demosaic_code


@pytest.mark.parametrize("pattern", ["RGGB", "BGGR", "GRBG", "GBRG"])
def test_a_red_scene_demosaics_to_red(pattern: str) -> None:
    channels = channel_of_pixels(pattern, (40, 60))
    level = np.array([3000, 800, 200], dtype=np.uint16)  # a red surface: R >> G >> B
    mosaic = level[channels]
    bgr = cv2.cvtColor(mosaic, demosaic_code(pattern))[10:30, 10:50].reshape(-1, 3).mean(axis=0)
    np.testing.assert_allclose(bgr, [200, 800, 3000], rtol=0.02)


def test_unknown_pattern_is_refused() -> None:
    with pytest.raises(ValueError, match="unknown Bayer pattern"):
        demosaic_code("RGBW")
