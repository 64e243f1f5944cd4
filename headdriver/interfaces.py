"""Interfaces of the head's devices: projector, cameras and lights.

Real drivers (DLP projector with a serial trigger, GigE/USB3 cameras, the light controller)
and the virtual twins in ``cell/sim`` implement these. Images are what the sensor gives:
``(h, w) uint16`` raw Bayer values, right-aligned (a 12-bit camera gives 0..4095).
"""

from __future__ import annotations

import abc
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from headdriver.device import Device


@dataclass(frozen=True)
class SensorInfo:
    """What a camera reports about itself, and its EMVA 1288 data sheet values.

    ``bayer_pattern`` names the colour filter of the 2x2 cell at pixel (0, 0), row by row,
    e.g. "RGGB"; ``black_level_dn`` is the dark offset the sensor adds to every pixel.
    ``electrons_per_dn`` and ``read_noise_e`` give the photon-transfer noise model
    ``sigma_dn^2 = (signal_dn - black) / electrons_per_dn + (read_noise_e / electrons_per_dn)^2``.
    """

    width: int
    height: int
    bit_depth: int
    bayer_pattern: str
    black_level_dn: float
    pixel_pitch_um: float
    model: str
    serial: str
    electrons_per_dn: float
    read_noise_e: float

    def noise_dn(self, signal_dn: np.ndarray) -> np.ndarray:
        """Temporal noise sigma (DN) expected at raw values ``signal_dn`` (data sheet model)."""
        electrons = (
            np.maximum(np.asarray(signal_dn, dtype=np.float32) - self.black_level_dn, 0)
            * self.electrons_per_dn
        )
        return np.sqrt(electrons + self.read_noise_e**2) / self.electrons_per_dn


class Projector(Device):
    """A pattern projector: a sequence of 8-bit images is loaded, then shown one at a time."""

    @property
    @abc.abstractmethod
    def resolution(self) -> tuple[int, int]:
        """(width, height) in projector pixels."""

    @abc.abstractmethod
    def load_sequence(self, frames: Sequence[np.ndarray]) -> None:
        """Upload patterns, each ``(height, width) uint8``; replaces any earlier sequence."""

    @abc.abstractmethod
    def show(self, index: int) -> None:
        """Project frame ``index`` of the loaded sequence until the next call."""

    @abc.abstractmethod
    def off(self) -> None:
        """Project nothing (light source dark). Always safe to call."""


class Camera(Device):
    """A global-shutter camera triggered by software, one frame per call."""

    @property
    @abc.abstractmethod
    def info(self) -> SensorInfo: ...

    @abc.abstractmethod
    def capture(self, exposure_ms: float) -> np.ndarray:
        """Expose for ``exposure_ms`` and return the raw frame, ``(h, w) uint16``."""


class Lights(Device):
    """A bank of named lights switched by one controller, at most one on at a time."""

    @property
    @abc.abstractmethod
    def names(self) -> tuple[str, ...]: ...

    @abc.abstractmethod
    def switch_on(self, name: str) -> None:
        """Switch ``name`` on and every other light off."""

    @abc.abstractmethod
    def all_off(self) -> None:
        """Switch every light off. Always safe to call."""

    @abc.abstractmethod
    def lit(self) -> str | None:
        """The light that is on, or None."""
