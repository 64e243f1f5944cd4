"""Display colour: averaging overlapping measurements is for viewing, and marked as such."""

from __future__ import annotations

import numpy as np
import pytest

from scancolour.display import DISPLAY_ONLY_NOTE, display_colour


def _measurement(
    rng: np.random.Generator, offset_mm: float, n: int = 4000
) -> tuple[np.ndarray, np.ndarray]:
    points = np.column_stack(
        [rng.uniform(0, 20, n) + offset_mm, rng.uniform(0, 20, n), np.zeros(n)]
    )
    lab = np.array([50.0, 20.0, -10.0]) + rng.normal(0.0, 1.0, (n, 3))
    return points, lab


def test_overlapping_measurements_average_towards_the_common_colour_without_touching_the_data() -> (
    None
):
    rng = np.random.default_rng(7)
    (p0, c0), (p1, c1) = _measurement(rng, 0.0), _measurement(rng, 10.0)
    c0[5] = np.nan
    before = [c0.copy(), c1.copy()]
    shown = display_colour([p0, p1], [c0, c1], radius_mm=0.5)
    np.testing.assert_array_equal(c0, before[0])
    np.testing.assert_array_equal(c1, before[1])
    assert shown.note == DISPLAY_ONLY_NOTE and not shown.lab[0].flags.writeable
    assert [len(m) for m in shown.lab] == [len(p0), len(p1)]
    overlap = p0[:, 0] > 10.5
    spread_shown = np.nanstd(shown.lab[0][overlap] - [50.0, 20.0, -10.0], axis=0)
    assert (spread_shown < 0.5).all()  # about 1 / sqrt(neighbours) of the measured spread of 1
    assert np.isfinite(shown.lab[0][5]).all()  # a colourless point shows its neighbours' colour


def test_mismatched_inputs_are_refused() -> None:
    with pytest.raises(ValueError, match="matching"):
        display_colour([np.zeros((3, 3))], [np.zeros((2, 3))], radius_mm=1.0)
    with pytest.raises(ValueError, match="radius_mm"):
        display_colour([np.zeros((3, 3))], [np.zeros((3, 3))], radius_mm=0.0)


def test_lab_to_srgb8_on_known_colours() -> None:
    """White and mid grey (L* 50, the sRGB value 119) of D65; a saturated red stays red and
    a colour out of gamut is clipped; no colour is shown grey; the input is untouched."""
    from scancolour.srgb import NO_COLOUR_RGB, lab_to_srgb8

    lab = np.array(
        [
            [100.0, 0.0, 0.0],
            [50.0, 0.0, 0.0],
            [53.24, 80.09, 67.20],
            [60.0, 150.0, 0.0],
            [np.nan, np.nan, np.nan],
        ]
    )
    copy = lab.copy()
    rgb = lab_to_srgb8(lab)
    assert rgb.dtype == np.uint8 and np.array_equal(lab, copy, equal_nan=True)
    assert tuple(rgb[0]) == (255, 255, 255) and np.all(np.abs(rgb[1].astype(int) - 119) <= 1)
    assert rgb[2, 0] >= 254 and rgb[2, 1] <= 2 and rgb[2, 2] <= 2  # sRGB red, (255, 0, 0)
    assert rgb[3, 0] == 255 and rgb[3, 2] > rgb[3, 1]
    assert tuple(rgb[4]) == NO_COLOUR_RGB


@pytest.mark.parametrize("illuminant", ["D65", "D50"])
def test_lab_to_srgb_matches_colour_science(illuminant: str) -> None:
    """The numpy conversion gives colour-science's own Lab_to_XYZ -> XYZ_to_sRGB (clipped)
    to 1e-12 over the whole Lab range, for the sRGB white and another one; float32 Lab gives
    float32 sRGB within 1e-5 of it."""
    import colour
    from scancolour.srgb import lab_to_srgb

    xy = colour.CCS_ILLUMINANTS["CIE 1931 2 Degree Standard Observer"][illuminant]
    rng = np.random.default_rng(3)
    lab = np.column_stack(
        [rng.uniform(0, 100, 5000), rng.uniform(-120, 120, 5000), rng.uniform(-120, 120, 5000)]
    )
    expected = np.clip(
        colour.XYZ_to_sRGB(colour.Lab_to_XYZ(lab, illuminant=xy), illuminant=xy), 0.0, 1.0
    )
    assert np.max(np.abs(lab_to_srgb(lab, illuminant_xy=xy) - expected)) < 1e-12
    single = lab_to_srgb(lab.astype(np.float32), illuminant_xy=xy)
    assert single.dtype == np.float32 and np.max(np.abs(single - expected)) < 1e-5
