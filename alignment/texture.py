"""The data layer's texture feature: where painted colour changes, independent of lighting,
per point in [0, 1] (0.5 where nothing changes); the texture stage (:mod:`alignment.texture_fit`)
registers neighbours by it.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import cast

import cv2
import numpy as np

from alignment import tolerances as tol
from scancolour.srgb import D65_2DEG_XY, lab_to_srgb


def hsl_saturation(rgb: np.ndarray) -> np.ndarray:
    """(n,) HSL saturation in [0, 1] of ``rgb`` (n, 3) in [0, 1]; 0 for greys, NaN for NaN rows."""
    red, green, blue = rgb[:, 0], rgb[:, 1], rgb[:, 2]
    high, low = (
        np.maximum(np.maximum(red, green), blue),
        np.minimum(np.minimum(red, green), blue),
    )  # faster than max(axis=1)
    lightness = (high + low) / 2
    denominator = 1.0 - np.abs(2 * lightness - 1.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(
            denominator > 1e-9, (high - low) / np.where(denominator > 1e-9, denominator, 1.0), 0.0
        )


def grid_spacing_mm(points: np.ndarray, pixel: np.ndarray) -> float:
    """The median distance (mm) between points of horizontally neighbouring pixels
    (``points`` (n, 3) of one camera, ``pixel`` (n, 2) (x, y)). A measurement's points come
    in the camera's row order, where neighbours follow one another; others are sorted first."""
    x, y = pixel[:, 0].astype(np.int64), pixel[:, 1].astype(np.int64)
    key = y * (int(x.max()) + 2) + x
    if not np.all(key[1:] > key[:-1]):
        order = np.argsort(key, kind="stable")
        points, key = points[order], key[order]
    neighbours = np.flatnonzero(key[1:] == key[:-1] + 1)
    if not len(neighbours):
        raise ValueError(
            "no two points lie on neighbouring pixels: "
            "the texture feature needs an organised measurement"
        )
    squared = cast(
        np.ndarray, sum((points[1:, k] - points[:-1, k]) ** 2 for k in range(3))
    )  # every two consecutive points, column by column
    return float(np.median(np.sqrt(squared[neighbours])))


def gaussian_blur(image: np.ndarray, sigma_px: float, *, outside_zero: bool = False) -> np.ndarray:
    """``image`` (rows, columns) float64 blurred by a Gaussian of ``sigma_px`` pixels (to four
    sigmas), beyond its edge zero or (default) mirrored: scipy.ndimage.gaussian_filter's
    figures (to rounding) through OpenCV, which is faster."""
    edge = cv2.BORDER_CONSTANT if outside_zero else cv2.BORDER_REFLECT
    return cv2.GaussianBlur(np.asarray(image, dtype=np.float64), (0, 0), sigma_px, borderType=edge)


def _blurred(values: np.ndarray, weight: np.ndarray, sigma_px: float) -> np.ndarray:
    total = gaussian_blur(weight, sigma_px, outside_zero=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return gaussian_blur(values * weight, sigma_px, outside_zero=True) / total


def texture_feature(
    points: np.ndarray,
    lab: np.ndarray,
    camera: np.ndarray,
    pixel: np.ndarray,
    *,
    illuminant_xy: np.ndarray = D65_2DEG_XY,
    radii_mm: tuple[float, float] = tol.FEATURE_RADII_MM,
    spacings_mm: Mapping[int, float] | None = None,
) -> np.ndarray:
    """(n,) float64 in [0, 1]: the difference of Gaussians (``radii_mm`` inner, outer) of the
    HSL saturation of each point's colour. ``points`` (n, 3) mm, ``lab`` (n, 3) CIELab
    relative to ``illuminant_xy``, ``camera`` (n,) and ``pixel`` (n, 2) (x, y) the grid the
    points were measured on; ``spacings_mm``: cameras' :func:`grid_spacing_mm` already known
    (the others are measured). Points without colour get 0.5. Inputs are not modified.

    CIELab -> sRGB -> HSL saturation drops brightness and shading and keeps paint edges; the
    difference of Gaussians over two fixed radii on the surface
    (:data:`alignment.tolerances.FEATURE_RADII_MM`) keeps the edges between paints and drops
    both point noise and slow changes. A measurement is an organised pixel grid, so the
    Gaussians run on each camera's image grid (σ in pixels = radius / the point spacing
    there), weighted by which pixels hold a point: far cheaper than searching neighbours in
    3D. The feature is mapped to [0, 1], 0.5 where nothing changes."""
    known = dict(spacings_mm or {})
    saturation = hsl_saturation(lab_to_srgb(lab, illuminant_xy=illuminant_xy))
    dog = np.zeros(len(points))
    for c in np.unique(camera):
        rows = np.flatnonzero(camera == c)
        x, y = pixel[rows, 0].astype(np.int64), pixel[rows, 1].astype(np.int64)
        grid, weight = np.zeros((y.max() + 1, x.max() + 1)), np.zeros((y.max() + 1, x.max() + 1))
        valid = np.isfinite(saturation[rows])
        grid[y[valid], x[valid]], weight[y[valid], x[valid]] = saturation[rows][valid], 1.0
        spacing = known[int(c)] if int(c) in known else grid_spacing_mm(points[rows], pixel[rows])
        inner, outer = (_blurred(grid, weight, r / spacing) for r in radii_mm)
        dog[rows] = np.nan_to_num((inner - outer)[y, x]) * valid
    scale = np.percentile(np.abs(dog), 99) if np.any(dog) else 1.0
    return np.clip(0.5 + dog / (2 * max(scale, 1e-6)), 0.0, 1.0)
