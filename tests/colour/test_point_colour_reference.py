"""Per-point colour from six images: corrected for the light received, highlights kept out
by the mirror angle, faint images dropped; against a known colour and a known model."""

from __future__ import annotations

import numpy as np

import colour
from scancolour.model_forms import ModelForm
from scancolour.models import fit_colour_model
from scancolour.point_colour import ColourSettings
from scancolour.point_colour_reference import point_colour

D65_XY = np.array([0.31272, 0.32903])
M = np.array(
    [[0.41, 0.36, 0.18], [0.21, 0.72, 0.07], [0.02, 0.12, 0.95]]
)  # camera RGB -> XYZ, exactly linear
TRUE_XYZ = np.array([0.30, 0.25, 0.12])


def _model():
    rng = np.random.default_rng(11)
    rgb = rng.uniform(0.05, 1.0, (24, 3))
    return fit_colour_model(rgb, rgb @ M.T, ModelForm("linear", 1), illuminant_xy=D65_XY)


def _images(points: int, irradiance: np.ndarray) -> np.ndarray:
    """(points, 6, 3) camera RGB of the true colour under each light's irradiance."""
    rgb = np.linalg.solve(M, TRUE_XYZ)
    return irradiance[..., None] * rgb


def test_the_light_received_is_divided_out_and_highlights_in_the_cone_are_not_used() -> None:
    irradiance = np.tile([1.0, 0.6, 0.3, 0.45, 0.8, 0.5], (4, 1))
    rgb = _images(4, irradiance)
    mirror = np.full((4, 6), 40.0)
    mirror[:, [0, 3, 4]] = 5.0  # three lights' mirror images: highlights
    rgb[:, [0, 3, 4]] += 0.2  # a white highlight on top of the colour
    result = point_colour(
        rgb,
        np.zeros((4, 6), bool),
        irradiance,
        mirror,
        np.ones(6),
        [_model()] * 6,
        illuminant_xy=D65_XY,
    )
    true_lab = colour.XYZ_to_Lab(TRUE_XYZ, D65_XY)
    np.testing.assert_allclose(result.lab, np.tile(true_lab, (4, 1)), atol=1e-6)
    assert (result.images == 3).all()


def test_with_every_light_in_the_cone_the_two_farthest_are_used_and_faint_ones_never() -> None:
    irradiance = np.array(
        [[1.0, 1.0, 1.0, 1.0, 1.0, 0.1]]
    )  # the last light barely reaches the point
    rgb = _images(1, irradiance)
    mirror = np.array([[2.0, 3.0, 9.0, 4.0, 11.0, 14.0]])
    rgb[0, [0, 1, 3]] += 0.3  # the three nearest the mirror direction show highlights
    result = point_colour(
        rgb,
        np.zeros((1, 6), bool),
        irradiance,
        mirror,
        np.ones(6),
        [_model()] * 6,
        illuminant_xy=D65_XY,
        settings=ColourSettings(min_irradiance_ratio=0.25),
    )
    assert result.images[0] == 2  # lights 2 and 4; light 5 is farther but too faint
    np.testing.assert_allclose(result.xyz[0], TRUE_XYZ, atol=1e-9)


def test_a_polynomial_light_that_reaches_no_point_is_skipped() -> None:
    rng = np.random.default_rng(12)
    chart = rng.uniform(0.05, 1.0, (24, 3))
    cubic_lab = fit_colour_model(
        chart, chart @ M.T, ModelForm("cube-root-lab", 1), illuminant_xy=D65_XY
    )
    irradiance = np.tile(
        [1.0, 0.8, 0.6, 0.05, 0.9, 0.7], (3, 1)
    )  # light 3 barely reaches any point
    models = [_model()] * 3 + [cubic_lab] + [_model()] * 2
    result = point_colour(
        _images(3, irradiance),
        np.zeros((3, 6), bool),
        irradiance,
        np.full((3, 6), 40.0),
        np.ones(6),
        models,
        illuminant_xy=D65_XY,
    )
    assert (result.images == 5).all()
    np.testing.assert_allclose(result.xyz, np.tile(TRUE_XYZ, (3, 1)), atol=1e-9)
