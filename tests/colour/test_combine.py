"""Combining the lights' CIELab into one per point: a highlight and a shadow are rejected."""

from __future__ import annotations

import numpy as np
import pytest

from scancolour.combine import combine_lab

TRUE_LAB = np.array([52.0, 18.0, -7.0])


def _six_images(points: int, seed: int) -> np.ndarray:
    """(points, 6, 3): the true colour with 0.2 dE noise; image 1 a highlight, image 4 a shadow."""
    rng = np.random.default_rng(seed)
    lab = TRUE_LAB + 0.2 * rng.standard_normal((points, 6, 3))
    lab[:, 1] = [88.0, 2.0, 4.0]  # a specular highlight: bright, the light's own colour
    lab[:, 4] = [14.0, 3.0, 9.0]  # a cast shadow: dark, the ambient's colour
    return lab


@pytest.mark.parametrize("ab_statistic", ["median", "mean"])
def test_a_highlight_and_a_shadow_do_not_reach_the_colour(ab_statistic: str) -> None:
    lab = _six_images(200, seed=1)
    result = combine_lab(lab, np.ones((200, 6), dtype=bool), ab_statistic=ab_statistic)
    error = np.linalg.norm(result.lab - TRUE_LAB, axis=1)
    assert error.max() < 0.6, f"up to {error.max():.2f} dE76 from the true colour"
    assert not result.used[:, 1].any() and not result.used[:, 4].any()
    assert (result.images == 6).all() and (result.used.sum(axis=1) == 4).all()


def test_dropped_images_are_not_used_and_two_images_are_averaged() -> None:
    lab = _six_images(3, seed=2)
    usable = np.ones((3, 6), dtype=bool)
    usable[0, 1] = (
        False  # the highlight was dropped earlier (saturated): the shadow still goes as the minimum
    )
    usable[1] = [True, False, True, False, False, False]  # two images: nothing to reject
    usable[2] = False
    result = combine_lab(lab, usable, ab_statistic="mean")
    assert np.linalg.norm(result.lab[0] - TRUE_LAB) < 0.6
    np.testing.assert_allclose(result.lab[1], lab[1, [0, 2]].mean(axis=0))
    assert np.isnan(result.lab[2]).all() and result.images[2] == 0


def test_inputs_are_not_modified_and_bad_arguments_are_refused() -> None:
    lab = _six_images(10, seed=3)
    usable = np.ones((10, 6), dtype=bool)
    lab_before, usable_before = lab.copy(), usable.copy()
    combine_lab(lab, usable)
    np.testing.assert_array_equal(lab, lab_before)
    np.testing.assert_array_equal(usable, usable_before)
    with pytest.raises(ValueError, match="ab_statistic"):
        combine_lab(lab, usable, ab_statistic="mode")
    with pytest.raises(ValueError, match=r"\(n, k, 3\)"):
        combine_lab(lab[..., :2], usable)
