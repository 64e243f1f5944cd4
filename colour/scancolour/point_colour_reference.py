"""Per-point colour, the numpy reference: each light's image corrected for the light the point
received, turned into XYZ and CIELab by that camera-light pair's model, and the lights
combined. Documentary data: nothing here smooths or averages between points or measurements.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

import colour
from scancolour.combine import combine_lab
from scancolour.models import ColourModel
from scancolour.point_colour import ColourSettings, PointColour


def usable_images(
    rgb: np.ndarray,
    saturated: np.ndarray,
    irradiance_ratio: np.ndarray,
    mirror_deg: np.ndarray,
    settings: ColourSettings,
) -> np.ndarray:
    """(n, k) bool: unsaturated, lit well enough, with signal in every channel, and outside
    the specular cone (or among the ``min_images`` farthest from it). An image is dropped for
    a point where its light barely reaches the point (its irradiance there below
    ``min_irradiance_ratio`` of what it gave on the chart it was calibrated on): scaling a
    faint signal up would only scale its noise."""
    lit = ~saturated & (irradiance_ratio >= settings.min_irradiance_ratio) & (rgb > 0).all(axis=2)
    outside = lit & (mirror_deg >= settings.specular_cone_deg)
    short = outside.sum(axis=1) < settings.min_images
    if short.any():
        angles = np.where(lit[short], mirror_deg[short], -np.inf)
        rank = np.argsort(np.argsort(-angles, axis=1), axis=1)
        outside[short] = lit[short] & (rank < settings.min_images)
    return outside


def _signals(
    rgb: np.ndarray, saturated: np.ndarray, irradiance: np.ndarray, lit: np.ndarray
) -> np.ndarray:
    with np.errstate(divide="ignore", invalid="ignore"):
        signal = rgb[..., 1] / irradiance
    return np.where(saturated, np.inf, np.where(lit, signal, np.nan)).astype(np.float32)


def point_colour(
    rgb: np.ndarray,
    saturated: np.ndarray,
    irradiance: np.ndarray,
    mirror_deg: np.ndarray,
    chart_irradiance: Sequence[float],
    models: Sequence[ColourModel],
    *,
    illuminant_xy: np.ndarray,
    settings: ColourSettings = ColourSettings(),
    keep_signals: bool = False,
) -> PointColour:
    """Colour of n points from k lights' images.

    rgb: (n, k, 3) linear camera RGB of the light alone (ambient removed); saturated: (n, k)
    bool; irradiance: (n, k) each light's relative irradiance at each point
    (:func:`scancolour.lighting.relative_irradiance`); mirror_deg: (n, k) each light's
    mirror angle (:func:`scancolour.lighting.mirror_angle_deg`); chart_irradiance: (k,) the
    same on the chart the models were fitted on; models: (k,) each light's model for this
    camera;
    ``keep_signals``: also return each image's corrected signal (to inspect highlights).
    """
    rgb, irradiance = np.asarray(rgb, dtype=np.float64), np.asarray(irradiance, dtype=np.float64)
    usable_ratio = (
        irradiance / np.asarray(chart_irradiance)[None, :] >= settings.min_irradiance_ratio
    )
    usable = usable_images(
        rgb, saturated, irradiance / np.asarray(chart_irradiance)[None, :], mirror_deg, settings
    )
    lab = np.full(rgb.shape, np.nan)
    for j, model in enumerate(models):
        rows = np.flatnonzero(usable[:, j])
        xyz = model.apply(rgb[rows, j] / irradiance[rows, j, None])
        lab[rows, j] = colour.XYZ_to_Lab(xyz, illuminant_xy)
    combined = combine_lab(lab, usable, ab_statistic=settings.ab_statistic)
    xyz = np.asarray(colour.Lab_to_XYZ(combined.lab, illuminant_xy), dtype=np.float64)
    return PointColour(
        xyz,
        combined.lab,
        combined.images.astype(np.uint8),
        _signals(rgb, saturated, irradiance, usable_ratio) if keep_signals else None,
    )
