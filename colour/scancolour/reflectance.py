"""Reference colours: CIE XYZ of reflectance spectra under CIE D65 for the CIE 1931 2 degree
observer, on the 0-1 scale (a perfect white diffuser has Y = 1), and that white's xy."""

from __future__ import annotations

import numpy as np

import colour

ILLUMINANT = "D65"
OBSERVER = "CIE 1931 2 Degree Standard Observer"


def _cmfs_and_illuminant(shape: colour.SpectralShape) -> tuple:
    with colour.utilities.suppress_warnings(
        colour_runtime_warnings=True
    ):  # interpolating 1 nm data to 5 nm is intended
        cmfs = colour.MSDS_CMFS[OBSERVER].copy().align(shape)
        illuminant = colour.SDS_ILLUMINANTS[ILLUMINANT].copy().align(shape)
    return cmfs, illuminant


def reference_xyz(reflectances: np.ndarray, shape: colour.SpectralShape) -> np.ndarray:
    """(k, 3) XYZ of ``reflectances`` (k, m) sampled on ``shape`` (m wavelengths)."""
    cmfs, illuminant = _cmfs_and_illuminant(shape)
    values = np.asarray(reflectances, dtype=np.float64)
    if values.ndim != 2 or values.shape[1] != len(shape.wavelengths):
        raise ValueError(
            f"reflectances must be (k, {len(shape.wavelengths)}) on {shape}, got {values.shape}"
        )
    xyz = colour.msds_to_XYZ(values, cmfs, illuminant, method="Integration", shape=shape)
    return np.asarray(xyz, dtype=np.float64) / 100.0


def white_xy(shape: colour.SpectralShape) -> np.ndarray:
    """(2,) chromaticity of the perfect white diffuser under the illuminant on ``shape``
    (0.31272, 0.32903 on 380-780 nm at 5 nm, not quite the tabulated 0.3127, 0.3290)."""
    white = reference_xyz(np.ones((1, len(shape.wavelengths))), shape)[0]
    return white[:2] / white.sum()
