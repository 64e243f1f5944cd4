"""The virtual camera sensor: electrons to 12-bit numbers, with realistic noise, by values
from EMVA 1288 data sheets of the design's camera class (:class:`SensorModel`).
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SensorModel:
    """A 12-bit camera sensor's design values, and where they come from.

    The design's cameras are 9 MP, 3.69 um-pixel, 12-bit global-shutter colour sensors (the
    Sony ICX814 class). EMVA 1288 data sheets of such cameras give a saturation capacity of
    roughly 12-16 ke- and a temporal dark noise of roughly 8-12 e-; we take 15 ke- and 10 e-
    (docs/library-traps.md: a 10-20 ke- full well gives a fringe modulation to noise ratio
    B / sigma_I of roughly 20-90). Photo-response non-uniformity 0.5 % and dark-signal
    non-uniformity 2 e- (typical EMVA values) are fixed per sensor serial
    (:func:`fixed_pattern`). Shot noise is Poisson, drawn as a Gaussian of variance equal to
    the signal (accurate above ~20 e-), together with the read noise as one Gaussian; the well
    clips at its capacity, the ADC adds the black level and clips at its largest code
    (:func:`cell.sim.render.kernels.expose_view` does the per-pixel work).
    """

    full_well_e: float = 15000.0
    read_noise_e: float = 10.0
    bit_depth: int = 12
    black_level_dn: float = 64.0
    prnu_fraction: float = 0.005
    dsnu_e: float = 2.0
    dark_current_e_per_s: float = 5.0

    @property
    def max_dn(self) -> int:
        return (1 << self.bit_depth) - 1

    adc_full_scale_fraction: float = 0.95

    @property
    def gain_dn_per_e(self) -> float:
        """DN per electron: the ADC's largest code is reached at 95 % of the full well, so a
        saturated pixel reads exactly ``max_dn`` as on real cameras."""
        return (self.max_dn - self.black_level_dn) / (
            self.adc_full_scale_fraction * self.full_well_e
        )


@dataclass(frozen=True)
class FixedPattern:
    """Per-pixel gain (PRNU) and offset (DSNU, electrons) of one sensor, (h, w) float32."""

    gain: np.ndarray
    offset_e: np.ndarray


def fixed_pattern(sensor: SensorModel, shape: tuple[int, int], serial: str) -> FixedPattern:
    """The fixed-pattern noise of the sensor with this serial (the same every run)."""
    rng = np.random.default_rng(zlib.crc32(serial.encode()))
    gain = 1.0 + sensor.prnu_fraction * rng.standard_normal(shape, dtype=np.float32)
    offset = sensor.dsnu_e * rng.standard_normal(shape, dtype=np.float32)
    return FixedPattern(gain.astype(np.float32), offset.astype(np.float32))
