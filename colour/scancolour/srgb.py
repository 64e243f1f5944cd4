"""CIELab to 8-bit sRGB, for exchange formats that hold only RGB (E57 viewers) and for the
alignment's texture feature; the documentary colour stays the CIELab
(:mod:`scancolour.point_colour_reference`).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

import colour

D65_2DEG_XY = colour.CCS_ILLUMINANTS["CIE 1931 2 Degree Standard Observer"]["D65"]
NO_COLOUR_RGB = (128, 128, 128)
"""What a point without colour (NaN CIELab) is shown as."""
_EPSILON = 6.0 / 29.0  # CIE 1976: where the cube root gives way to the linear segment


@lru_cache(maxsize=8)
def _xyz_to_linear_srgb(illuminant_xy: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
    """The white's XYZ (3,) for Y = 1 and the (3, 3) matrix from XYZ relative to it to linear
    sRGB."""
    xy = np.asarray(illuminant_xy, dtype=np.float64)
    matrix = colour.XYZ_to_RGB(
        np.eye(3), colourspace="sRGB", illuminant=xy, apply_cctf_encoding=False
    ).T
    return colour.xy_to_XYZ(xy), matrix


def lab_to_srgb(lab: np.ndarray, *, illuminant_xy: np.ndarray = D65_2DEG_XY) -> np.ndarray:
    """(n, 3) sRGB in [0, 1] (IEC 61966-2-1, D65, gamma-encoded) of ``lab`` (n, 3) CIELab
    relative to ``illuminant_xy`` (chromatically adapted to D65 where it differs, CAT02), in
    ``lab``'s float type (float32 stays float32, which is faster; anything else float64);
    out-of-gamut colours clipped, NaN rows NaN. ``lab`` is not modified.

    CIE 1976 L*a*b* -> XYZ (relative to the given white), chromatic adaptation to D65 and the
    sRGB primaries (one 3 x 3 matrix, taken from colour-science's own ``XYZ_to_sRGB``),
    clipping, and the IEC 61966-2-1 encoding, written out in numpy: colour-science's figures
    to rounding, several times faster, which matters for a day's 25 million points."""
    lab = np.asarray(lab)
    lab = lab.astype(lab.dtype if lab.dtype == np.float32 else np.float64, copy=False)
    white, matrix = (
        a.astype(lab.dtype)
        for a in _xyz_to_linear_srgb(tuple(float(v) for v in np.asarray(illuminant_xy).ravel()))
    )
    fy = (lab[:, 0] + 16.0) / 116.0
    f = np.stack([fy + lab[:, 1] / 500.0, fy, fy - lab[:, 2] / 200.0], axis=1)
    xyz = np.where(f > _EPSILON, f**3, 3.0 * _EPSILON**2 * (f - 4.0 / 29.0)) * white
    linear = np.clip(xyz @ matrix.T, 0.0, 1.0)
    return np.where(linear <= 0.0031308, 12.92 * linear, 1.055 * linear ** (1.0 / 2.4) - 0.055)


def lab_to_srgb8(lab: np.ndarray, *, illuminant_xy: np.ndarray = D65_2DEG_XY) -> np.ndarray:
    """(n, 3) uint8 :func:`lab_to_srgb`, NaN rows NO_COLOUR_RGB."""
    encoded = lab_to_srgb(lab, illuminant_xy=illuminant_xy)
    valid = np.isfinite(encoded).all(axis=1)
    rgb = np.empty(encoded.shape, dtype=np.uint8)
    rgb[valid] = np.round(encoded[valid] * 255.0).astype(np.uint8)
    rgb[~valid] = NO_COLOUR_RGB
    return rgb
