"""The spectral sampling every spectrum of the virtual cell is resampled to."""

from __future__ import annotations

import numpy as np

import colour

SPECTRAL_SHAPE = colour.SpectralShape(380, 780, 5)
"""380-780 nm in 5 nm steps: the native range of colour-science's camera sensitivities,
ColorChecker and CIE 2017 colour-fidelity data, so nothing is extrapolated."""

WAVELENGTHS_NM = np.asarray(SPECTRAL_SHAPE.wavelengths, dtype=np.float64)
"""(81,) float64."""


def resampled(sd: colour.SpectralDistribution) -> np.ndarray:
    """Values of ``sd`` on :data:`SPECTRAL_SHAPE`, (81,) float64 (zero outside its range)."""
    aligned = sd.copy().align(
        SPECTRAL_SHAPE, extrapolator_kwargs={"method": "Constant", "left": 0, "right": 0}
    )
    return np.asarray(aligned.values, dtype=np.float64)
