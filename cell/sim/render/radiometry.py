"""Spectral radiometry of the virtual cell: sources, the camera's colour filters, and the
per-material responses every pixel is shaded with, relative to an 18 % grey in green
(:data:`REFERENCE_GREY`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import colour
from cell.sim.room.spectral import SPECTRAL_SHAPE, resampled

REFERENCE_GREY = 0.18
"""Responses are normalised so that 1.0 means "what an 18 % grey Lambertian surface gives in
the green channel": a source's strength is then stated as electrons per millisecond on that
reference (:class:`SourceSpec`), which is how the exposure levels of
:mod:`cell.sim.render.sources` are set."""


def camera_sensitivities() -> np.ndarray:
    """(3, 81) float64, R, G, B rows on SPECTRAL_SHAPE, each peaking at 1: colour-science's
    measured 'Nikon 5100 (NPL)' camera."""
    msds = colour.MSDS_CAMERA_SENSITIVITIES["Nikon 5100 (NPL)"].copy().align(SPECTRAL_SHAPE)
    values = np.asarray(msds.values, dtype=np.float64).T
    return values / values.max(axis=1, keepdims=True)


def led_spectrum(mix_b5: float) -> np.ndarray:
    """(81,) a white LED blending LED-B4 and LED-B5 by ``mix_b5`` (0..1), unit peak.

    LED-B4 (5109 K) and LED-B5 (6598 K) are colour-science's illuminants; the six measuring
    lights are blends near 5650 K, each panel a slightly different blend, as real panels
    differ, and the projector is LED-B4 (:mod:`cell.sim.render.sources`).
    """
    b4 = resampled(colour.SDS_ILLUMINANTS["LED-B4"])
    b5 = resampled(colour.SDS_ILLUMINANTS["LED-B5"])
    spd = (1 - mix_b5) * b4 / b4.max() + mix_b5 * b5 / b5.max()
    return spd / spd.max()


def named_spectrum(name: str) -> np.ndarray:
    spd = resampled(colour.SDS_ILLUMINANTS[name])
    return spd / spd.max()


def correlated_colour_temperature(spd: np.ndarray) -> float:
    """CCT (K) of a spectrum (81,) on SPECTRAL_SHAPE (CIE 1931 2 deg observer)."""
    sd = colour.SpectralDistribution(dict(zip(SPECTRAL_SHAPE.wavelengths, spd, strict=True)))
    with colour.utilities.suppress_warnings(
        colour_runtime_warnings=True
    ):  # 1 nm -> 5 nm is intended
        cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"].copy().align(SPECTRAL_SHAPE)
    xy = colour.XYZ_to_xy(
        colour.sd_to_XYZ(sd, cmfs=cmfs, illuminant=colour.sd_ones(SPECTRAL_SHAPE))
    )
    return float(colour.xy_to_CCT(xy, method="Hernandez 1999"))


@dataclass(frozen=True)
class SourceSpec:
    """A light source: relative spectrum (81,) and strength.

    ``reference_e_per_ms``: electrons per ms that an 18 % grey Lambertian facing the source at
    ``reference_distance_mm`` on its axis gives in the green channel. Emission falls off as
    ``cos(angle off axis) ** emission_exponent`` (1 = Lambertian panel).
    """

    name: str
    spectrum: np.ndarray
    reference_e_per_ms: float
    reference_distance_mm: float
    emission_exponent: float = 1.0


def response_table(
    spectrum: np.ndarray, reflectances: np.ndarray, sensitivities: np.ndarray
) -> np.ndarray:
    """(3, k) responses of k reflectances (k, 81) under ``spectrum``, relative to 18 % grey in G."""
    reference = REFERENCE_GREY * float(np.sum(spectrum * sensitivities[1]))
    return (sensitivities * spectrum) @ np.asarray(reflectances).T / reference
