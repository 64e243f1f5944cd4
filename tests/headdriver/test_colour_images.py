"""Colour images to camera RGB: a known mosaic gives back its colour, ambient removed."""

from __future__ import annotations

import numpy as np
import pytest

from headdriver.bayer import channel_of_pixels
from headdriver.colour_images import ColourImage, demosaiced, light_only, rgb_at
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


def _noisy_image(rgb: tuple[float, float, float], seed: int, shape: tuple[int, int] = (60, 80)) -> ColourImage:
    noise = np.random.default_rng(seed).normal(0.0, 20.0, shape + (3,))
    values = np.clip(np.asarray(rgb) + noise + 64.0, 0, 4095).round().astype(np.uint16)
    return ColourImage(values, np.zeros(shape, dtype=bool))


def test_pooled_chroma_keeps_green_and_cuts_the_noise_of_the_channel_ratios() -> None:
    image, ambient = _noisy_image((900.0, 600.0, 300.0), seed=1), ColourImage(np.full((60, 80, 3), 64, np.uint16), np.zeros((60, 80), bool))
    own, pooled = light_only(image, ambient, 1), light_only(image, ambient, 5)
    np.testing.assert_array_equal(pooled.rgb[..., 1], own.rgb[..., 1])  # lightness stays at the pixel
    inner = (slice(5, -5), slice(5, -5))
    ratio = lambda rgb: rgb[inner][..., 0] / rgb[inner][..., 1]  # noqa: E731
    assert abs(np.median(ratio(pooled.rgb)) - 1.5) < 0.01
    assert np.std(ratio(pooled.rgb)) < 0.3 * np.std(ratio(own.rgb))  # 5 x 5: about 5 times less
    assert not np.shares_memory(pooled.rgb, image.rgb)


def test_pooled_chroma_marks_the_window_around_a_saturated_pixel() -> None:
    image = _noisy_image((900.0, 600.0, 300.0), seed=2)
    saturated = np.zeros((60, 80), bool)
    saturated[30, 40] = True
    pooled = light_only(ColourImage(image.rgb, saturated), ColourImage(np.zeros_like(image.rgb), np.zeros_like(saturated)), 5)
    assert pooled.saturated[28:33, 38:43].all() and pooled.saturated.sum() == 25
    with pytest.raises(ValueError, match="odd"):
        light_only(image, image, 4)
