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


def _noisy_mosaic(rgb: tuple[float, float, float], seed: int) -> np.ndarray:
    noise = np.random.default_rng(seed).normal(0.0, 20.0, (INFO.height, INFO.width))
    return np.clip(_mosaic(rgb).astype(float) + noise, 0, 4095).round().astype(np.uint16)


def test_pooled_chroma_keeps_green_and_cuts_the_noise_of_the_channel_ratios() -> None:
    raw, dark = _noisy_mosaic((900.0, 600.0, 300.0), seed=1), _mosaic((0.0, 0.0, 0.0))
    pixels = np.stack(np.meshgrid(np.arange(6, 58), np.arange(6, 42)), axis=-1).reshape(-1, 2)
    own, _ = rgb_at(demosaiced(raw, INFO), demosaiced(dark, INFO), pixels)
    pooled, _ = rgb_at(demosaiced(raw, INFO, 5), demosaiced(dark, INFO, 5), pixels)
    np.testing.assert_array_equal(pooled[:, 1], own[:, 1])  # lightness stays at the pixel
    ratio = pooled[:, 0] / pooled[:, 1]
    assert abs(np.median(ratio) - 1.5) < 0.01
    assert np.std(ratio) < 0.5 * np.std(own[:, 0] / own[:, 1])


def test_pooled_chroma_marks_the_window_around_a_saturated_pixel() -> None:
    raw = _mosaic((900.0, 600.0, 300.0))
    raw[24, 32] = 4095
    image = demosaiced(raw, INFO, 5)
    assert image.saturated[23:26, 31:34].all() and image.saturated.sum() == 9  # demosaicing's 3 x 3
    assert image.window_saturated[21:28, 29:36].all() and image.window_saturated.sum() == 49  # widened by the 5 x 5 window
    dark = demosaiced(_mosaic((0.0, 0.0, 0.0)), INFO, 5)
    pixels = np.array([[30, 24], [36, 24]])  # in the window around the saturated pixel, and just outside it
    pooled, saturated = rgb_at(image, dark, pixels)
    own, _ = rgb_at(demosaiced(raw, INFO), demosaiced(_mosaic((0.0, 0.0, 0.0)), INFO), pixels)
    np.testing.assert_array_equal(pooled[0], own[0])  # touched: the pixel's own chromaticity
    assert not saturated.any()
    with pytest.raises(ValueError, match="odd"):
        demosaiced(raw, INFO, 4)
    with pytest.raises(ValueError, match="same chroma_window_px"):
        rgb_at(demosaiced(raw, INFO, 5), demosaiced(raw, INFO), np.array([[3, 3]]))


def test_an_exposure_stack_takes_the_longest_unsaturated_exposure_in_reference_units() -> None:
    from headdriver.colour_images import ExposureStack

    dark = demosaiced(_mosaic((0.0, 0.0, 0.0)), INFO)
    short = demosaiced(_mosaic((900.0, 800.0, 400.0)), INFO)
    long_raw = _mosaic((3640.0, 3240.0, 1640.0))
    long_raw[:, 32:] = 4095  # the right half saturates at the long exposure
    stack = ExposureStack((short, demosaiced(long_raw, INFO)), (dark, dark), (150.0, 600.0))
    pixels = np.array([[10, 20], [50, 20]])
    rgb, saturated = stack.rgb_at(pixels)
    np.testing.assert_allclose(rgb, [[910.0, 810.0, 410.0], [900.0, 800.0, 400.0]], atol=0.5)  # long, then short
    assert not saturated.any()
    with pytest.raises(ValueError, match="shortest first"):
        ExposureStack((short, short), (dark, dark), (600.0, 150.0))
