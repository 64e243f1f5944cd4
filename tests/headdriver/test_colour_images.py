"""Colour frames to camera RGB of a light alone: a known mosaic gives back its colour less
the ambient frame, bilinear demosaicing reproduces a linear ramp in every Bayer layout,
saturation is flagged where demosaicing and the chroma window read it, and an exposure
stack takes the longest unsaturated exposure."""

from __future__ import annotations

import numpy as np
import pytest

from headdriver.bayer import channel_of_pixels
from headdriver.colour_images import exposure_stack, pixel_rgb, rgb_at
from headdriver.interfaces import SensorInfo

INFO = SensorInfo(64, 48, 12, "RGGB", 64.0, 3.69, "test", "s1", 3.7, 2.4)
EVERY_PIXEL = np.stack(np.meshgrid(np.arange(64), np.arange(48)), axis=-1).reshape(-1, 2)


def _mosaic(
    rgb: tuple[float, float, float],
    black: float = 64.0,
    pattern: str = "RGGB",
    shape: tuple[int, int] = (48, 64),
) -> np.ndarray:
    channel = channel_of_pixels(pattern, shape)
    return (np.asarray(rgb)[channel] + black).round().astype(np.uint16)


def _noisy_mosaic(rgb: tuple[float, float, float], seed: int) -> np.ndarray:
    noise = np.random.default_rng(seed).normal(0.0, 20.0, (INFO.height, INFO.width))
    return np.clip(_mosaic(rgb).astype(float) + noise, 0, 4095).round().astype(np.uint16)


@pytest.mark.parametrize("window", [0, 3])
@pytest.mark.parametrize("shape", [(48, 64), (47, 63)], ids=["even", "odd"])
def test_a_uniform_colour_comes_back_in_its_own_channels_less_the_ambient(
    window: int, shape: tuple[int, int]
) -> None:
    info = SensorInfo(shape[1], shape[0], 12, "RGGB", 64.0, 3.69, "test", "s1", 3.7, 2.4)
    lit, ambient = (
        _mosaic((1800.0, 1200.0, 400.0), shape=shape),
        _mosaic((30.0, 20.0, 10.0), shape=shape),
    )
    stack = exposure_stack([lit], [ambient], info, [150.0], window)
    pixels = np.array(
        [[10, 10], [33, 20], [50, 40], [0, 0], [shape[1] - 1, shape[0] - 1]]
    )  # corners included
    rgb, saturated = stack.rgb_at(pixels)
    np.testing.assert_array_equal(
        rgb, np.tile([1770.0, 1180.0, 390.0], (5, 1))
    )  # R, G, B in that order
    assert not saturated.any()


@pytest.mark.parametrize("pattern", ["RGGB", "BGGR", "GRBG", "GBRG"])
def test_bilinear_demosaicing_reproduces_a_linear_ramp_in_every_bayer_layout(pattern: str) -> None:
    y, x = np.mgrid[0:48, 0:64].astype(float)
    truth = np.stack(
        [100 + 20 * x + 3 * y, 500 + 7 * x + 11 * y, 900 + 2 * x + 13 * y], axis=-1
    )  # (h, w, 3)
    channel = channel_of_pixels(pattern, (48, 64))
    raw = np.take_along_axis(truth, channel[..., None].astype(np.intp), axis=2)[..., 0].astype(
        np.int16
    )
    inside = EVERY_PIXEL[
        (EVERY_PIXEL[:, 0] > 0)
        & (EVERY_PIXEL[:, 0] < 63)
        & (EVERY_PIXEL[:, 1] > 0)
        & (EVERY_PIXEL[:, 1] < 47)
    ]
    rgb, saturated = pixel_rgb(raw, pattern, inside)
    np.testing.assert_array_equal(rgb, truth[inside[:, 1], inside[:, 0]])
    assert not saturated.any()


def test_pixels_next_to_a_saturated_value_are_flagged_in_the_image_or_the_ambient_frame() -> None:
    raw, ambient = _mosaic((1000.0, 1000.0, 1000.0)), _mosaic((0.0, 0.0, 0.0))
    raw[20, 30] = 4095
    ambient[40, 10] = 4095
    _, saturated = exposure_stack([raw], [ambient], INFO, [150.0]).rgb_at(EVERY_PIXEL)
    flagged = {tuple(p) for p in EVERY_PIXEL[saturated]}
    assert flagged == {(x, y) for x in range(29, 32) for y in range(19, 22)} | {
        (x, y) for x in range(9, 12) for y in range(39, 42)
    }


def test_a_camera_without_a_colour_filter_is_refused() -> None:
    mono = SensorInfo(64, 48, 12, "none", 64.0, 3.69, "test", "s2", 3.7, 2.4)
    with pytest.raises(ValueError, match="no Bayer pattern"):
        exposure_stack([_mosaic((1.0, 1.0, 1.0))], [_mosaic((0.0, 0.0, 0.0))], mono, [150.0])
    with pytest.raises(ValueError, match="odd"):
        exposure_stack([_mosaic((1.0, 1.0, 1.0))], [_mosaic((0.0, 0.0, 0.0))], INFO, [150.0], 2)


def test_pooled_chroma_keeps_green_and_cuts_the_noise_of_the_channel_ratios() -> None:
    raw, dark = _noisy_mosaic((900.0, 600.0, 300.0), seed=1), _mosaic((0.0, 0.0, 0.0))
    pixels = EVERY_PIXEL[
        (EVERY_PIXEL[:, 0] >= 6)
        & (EVERY_PIXEL[:, 0] < 58)
        & (EVERY_PIXEL[:, 1] >= 6)
        & (EVERY_PIXEL[:, 1] < 42)
    ]
    own, _ = exposure_stack([raw], [dark], INFO, [150.0], 0).rgb_at(pixels)
    pooled, _ = exposure_stack([raw], [dark], INFO, [150.0], 3).rgb_at(pixels)
    np.testing.assert_array_equal(pooled[:, 1], own[:, 1])  # lightness stays at the pixel
    ratio = pooled[:, 0] / pooled[:, 1]
    assert abs(np.median(ratio) - 1.5) < 0.01
    assert np.std(ratio) < 0.5 * np.std(own[:, 0] / own[:, 1])


def test_where_the_window_held_a_saturated_value_the_pixel_keeps_its_own_chromaticity() -> None:
    raw, dark = _noisy_mosaic((900.0, 600.0, 300.0), seed=2), _mosaic((0.0, 0.0, 0.0))
    raw[24, 32] = 4095  # in Bayer cell (12, 16): the windows of cells 11..13 x 15..17 hold it
    stack = exposure_stack([raw], [dark], INFO, [150.0], 3)
    touched = np.isnan(stack.chroma[0, :, :, 1])
    assert touched[11:14, 15:18].all() and touched.sum() == 9
    pixels = np.array(
        [[30, 22], [36, 24]]
    )  # in cell (11, 15), touched; in cell (12, 18), just outside
    pooled, saturated = stack.rgb_at(pixels)
    own, _ = pixel_rgb(stack.raw[0], INFO.bayer_pattern, pixels)
    np.testing.assert_array_equal(pooled[0], own[0])  # touched: the pixel's own chromaticity
    assert pooled[1, 0] != own[1, 0] and pooled[1, 1] == own[1, 1]  # outside: pooled red, own green
    assert not saturated.any()


def test_a_window_without_green_gives_no_red_or_blue() -> None:
    raw, ambient = _mosaic((900.0, 0.0, 300.0)), _mosaic((0.0, 0.0, 0.0))
    rgb, _ = rgb_at(
        exposure_stack([raw], [ambient], INFO, [150.0], 3).raw[0],
        exposure_stack([raw], [ambient], INFO, [150.0], 3).chroma[0],
        "RGGB",
        np.array([[10, 10]]),
    )
    assert rgb[0, 1] == 0.0 and np.isnan(rgb[0, 0]) and np.isnan(rgb[0, 2])


def test_an_exposure_stack_takes_the_longest_unsaturated_exposure_in_reference_units() -> None:
    dark = _mosaic((0.0, 0.0, 0.0))
    short = _mosaic((900.0, 800.0, 400.0))
    long_raw = _mosaic((3640.0, 3240.0, 1640.0))
    long_raw[:, 32:] = 4095  # the right half saturates at the long exposure
    stack = exposure_stack([short, long_raw], [dark, dark], INFO, [150.0, 600.0])
    pixels = np.array([[10, 20], [50, 20]])
    rgb, saturated = stack.rgb_at(pixels)
    np.testing.assert_array_equal(
        rgb, [[910.0, 810.0, 410.0], [900.0, 800.0, 400.0]]
    )  # long (in DN at 150 ms), then short
    assert not saturated.any()
    with pytest.raises(ValueError, match="shortest first"):
        exposure_stack([short, short], [dark, dark], INFO, [600.0, 150.0])


def test_sensors_past_15_bits_keep_their_range() -> None:
    deep = SensorInfo(64, 48, 16, "RGGB", 64.0, 3.69, "test", "s3", 3.7, 2.4)
    stack = exposure_stack(
        [_mosaic((60000.0, 40000.0, 20000.0))], [_mosaic((0.0, 0.0, 0.0))], deep, [150.0]
    )
    assert stack.raw.dtype == np.int32
    np.testing.assert_array_equal(
        stack.rgb_at(np.array([[9, 9]]))[0], [[60000.0, 40000.0, 20000.0]]
    )


@pytest.mark.parametrize("pattern", ["RGGB", "BGGR", "GRBG", "GBRG"])
def test_pooled_chroma_follows_a_colour_ramp_pixel_by_pixel_not_cell_by_cell(pattern: str) -> None:
    # red ramps along x, blue along y, green flat: each pixel's red/green and blue/green must
    # be the ramp at the pixel itself, not at the red or blue pixel of its 2 x 2 cell
    info = SensorInfo(64, 48, 12, pattern, 64.0, 3.69, "test", "s1", 3.7, 2.4)
    y, x = np.mgrid[0:48, 0:64]
    red, green, blue = 1000.0 + 20.0 * x, np.full(x.shape, 1000.0), 500.0 + 10.0 * y
    raw = (np.choose(channel_of_pixels(pattern, (48, 64)), [red, green, blue]) + 64.0).astype(
        np.uint16
    )
    stack = exposure_stack([raw], [_mosaic((0.0, 0.0, 0.0), pattern=pattern)], info, [150.0], 3)
    inside = EVERY_PIXEL[
        (EVERY_PIXEL[:, 0] >= 8)
        & (EVERY_PIXEL[:, 0] < 56)
        & (EVERY_PIXEL[:, 1] >= 8)
        & (EVERY_PIXEL[:, 1] < 40)
    ]
    rgb, _ = stack.rgb_at(inside)
    np.testing.assert_allclose(
        rgb[:, 0] / rgb[:, 1], (1000.0 + 20.0 * inside[:, 0]) / 1000.0, rtol=1e-12
    )
    np.testing.assert_allclose(
        rgb[:, 2] / rgb[:, 1], (500.0 + 10.0 * inside[:, 1]) / 1000.0, rtol=1e-12
    )
