"""CIELab to 8-bit sRGB, for exchange formats that hold only RGB (E57 viewers); the
documentary colour stays the CIELab (:mod:`scancolour.per_point`)."""

from __future__ import annotations

import colour
import numpy as np

D65_2DEG_XY = colour.CCS_ILLUMINANTS["CIE 1931 2 Degree Standard Observer"]["D65"]
NO_COLOUR_RGB = (128, 128, 128)
"""What a point without colour (NaN CIELab) is shown as."""


def lab_to_srgb(lab: np.ndarray, *, illuminant_xy: np.ndarray = D65_2DEG_XY) -> np.ndarray:
    """(n, 3) float64 sRGB in [0, 1] (IEC 61966-2-1, D65, gamma-encoded) of ``lab`` (n, 3)
    CIELab relative to ``illuminant_xy`` (chromatically adapted to D65 where it differs);
    out-of-gamut colours clipped, NaN rows NaN. ``lab`` is not modified."""
    lab = np.asarray(lab, dtype=np.float64)
    valid = np.isfinite(lab).all(axis=1)
    rgb = np.full(lab.shape, np.nan)
    rgb[valid] = np.clip(colour.XYZ_to_sRGB(colour.Lab_to_XYZ(lab[valid], illuminant=illuminant_xy), illuminant=illuminant_xy), 0.0, 1.0)
    return rgb


def lab_to_srgb8(lab: np.ndarray, *, illuminant_xy: np.ndarray = D65_2DEG_XY) -> np.ndarray:
    """(n, 3) uint8 :func:`lab_to_srgb`, NaN rows NO_COLOUR_RGB."""
    encoded = lab_to_srgb(lab, illuminant_xy=illuminant_xy)
    valid = np.isfinite(encoded).all(axis=1)
    rgb = np.empty(encoded.shape, dtype=np.uint8)
    rgb[valid] = np.round(encoded[valid] * 255.0).astype(np.uint8)
    rgb[~valid] = NO_COLOUR_RGB
    return rgb
