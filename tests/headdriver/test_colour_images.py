"""Colour images to camera RGB: a known mosaic gives back its colour, ambient removed."""

from __future__ import annotations

import numpy as np
import pytest

from headdriver.bayer import channel_of_pixels
from headdriver.colour_images import demosaiced, rgb_at
from headdriver.interfaces import SensorInfo

INFO = SensorInfo(64, 48, 12, "RGGB", 64.0, 3.69, "test", "s1", 3.7, 2.4)


def _mosaic(rgb: tuple[float, float, float], black: float = 64.0) -> np.ndarray:
    channel = channel_of_pixels(INFO.bayer_pattern, (INFO.height, INFO.width))
    return (np.asarray(rgb)[channel] + black).round().astype(np.uint16)


def test_a_uniform_colour_comes_back_in_its_own_channels_less_the_ambient() -> None:
    lit = demosaiced(_mosaic((1800.0, 1200.0, 400.0)), INFO)
    ambient = demosaiced(_mosaic((30.0, 20.0, 10.0)), INFO)
    pixels = np.array([[10, 10], [33, 20], [50, 40]])
    rgb, saturated = rgb_at(lit, ambient, pixels)
    np.testing.assert_allclose(rgb, np.tile([1770.0, 1180.0, 390.0], (3, 1)), atol=1.0)  # R, G, B in that order
    assert not saturated.any()


def test_pixels_next_to_a_saturated_value_are_flagged() -> None:
    raw = _mosaic((1000.0, 1000.0, 1000.0))
    raw[20, 30] = 4095
    image = demosaiced(raw, INFO)
    assert image.saturated[19:22, 29:32].all()
    assert image.saturated.sum() == 9


def test_a_camera_without_a_colour_filter_is_refused() -> None:
    mono = SensorInfo(64, 48, 12, "none", 64.0, 3.69, "test", "s2", 3.7, 2.4)
    with pytest.raises(ValueError, match="no Bayer pattern"):
        demosaiced(_mosaic((1.0, 1.0, 1.0)), mono)
