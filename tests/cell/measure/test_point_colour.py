"""A capture's colour frames become each light's exposure stack: at every colour exposure,
over the ambient frame of that exposure; an old single-exposure capture still reads, and
a capture with a light missing at one exposure is refused with the reason."""

from __future__ import annotations

import numpy as np
import pytest

from cell.measure.point_colour import ColourCaptureError, colour_images
from headdriver.capture_io import FrameRecord, RawCapture

CAMERA = {
    "name": "cam0",
    "width": 16,
    "height": 12,
    "bit_depth": 12,
    "bayer_pattern": "RGGB",
    "electrons_per_dn": 2.0,
    "read_noise_e": 5.0,
    "black_level_dn": 64,
}


def _capture(
    exposures: dict[str, tuple[float, ...]], level: dict[tuple[str, float], int]
) -> RawCapture:
    """Flat raw frames: light (or "ambient") at each exposure, each at ``level`` DN."""
    records, images = [], {}
    for light, times in exposures.items():
        for e, exposure in enumerate(times):
            file = f"cam0/colour_e{e}_{light}.png"
            kind, name = ("ambient", None) if light == "ambient" else ("colour", light)
            records.append(FrameRecord(file, "cam0", kind, exposure, light=name))
            images[file] = np.full((12, 16), level[(light, exposure)], np.uint16)
    return RawCapture({"cameras": [CAMERA]}, records, images)


def test_each_light_is_a_stack_over_the_ambient_frame_of_each_exposure() -> None:
    levels = {
        ("ambient", 150.0): 70,
        ("ambient", 600.0): 90,
        ("left", 150.0): 1070,
        ("left", 600.0): 4095,
        ("right", 150.0): 270,
        ("right", 600.0): 890,
    }
    stacks = colour_images(
        _capture(
            {"ambient": (150.0, 600.0), "left": (150.0, 600.0), "right": (150.0, 600.0)}, levels
        ),
        "cam0",
        chroma_window_cells=1,
    )
    assert sorted(stacks) == ["left", "right"] and stacks["left"].exposures_ms == (150.0, 600.0)
    np.testing.assert_array_equal(
        stacks["right"].raw[:, 0, 0], [200, 800]
    )  # each exposure less its own ambient frame
    pixels = np.array([[8, 6]])
    left, left_saturated = stacks["left"].rgb_at(pixels)  # saturated at 600 ms: the 150 ms image
    right, right_saturated = stacks["right"].rgb_at(pixels)  # 600 ms, in DN at 150 ms
    np.testing.assert_allclose(left[0], [1000.0] * 3)
    np.testing.assert_allclose(right[0], [200.0] * 3)
    assert not left_saturated[0] and not right_saturated[0]


def test_a_single_exposure_capture_reads_as_stacks_of_one() -> None:
    levels = {("ambient", 150.0): 70, ("left", 150.0): 570}
    stacks = colour_images(_capture({"ambient": (150.0,), "left": (150.0,)}, levels), "cam0")
    rgb, _ = stacks["left"].rgb_at(np.array([[8, 6]]))
    np.testing.assert_allclose(rgb[0], [500.0] * 3)


def test_a_light_missing_at_one_exposure_is_refused() -> None:
    levels = {("ambient", 150.0): 70, ("ambient", 600.0): 90, ("left", 150.0): 570}
    with pytest.raises(
        ColourCaptureError, match=r"cam0 under left .*\[150\.0\].*\[150\.0, 600\.0\].*incomplete"
    ):
        colour_images(_capture({"ambient": (150.0, 600.0), "left": (150.0,)}, levels), "cam0")
    with pytest.raises(ColourCaptureError, match="no ambient frame for cam0"):
        colour_images(_capture({"left": (150.0,)}, levels), "cam0")
