"""Motifs of the matte painted band: a malachite vine with leaves and azurite flowers on a
lead-white ground, between azurite border lines."""

from __future__ import annotations

import numpy as np

from cell.sim.decoration.motifs import lay, soft_mask
from cell.sim.decoration.shapes import Box


class BandMotifs:
    """Band painting over ``band``; pigment indices for ground, vine/leaves, flowers/borders."""

    WAVELENGTH_MM, AMPLITUDE_MM = 160.0, 22.0

    def __init__(self, band: Box, ground: int, green: int, blue: int, seed: int) -> None:
        self.band, self.ground, self.green, self.blue = band, ground, green, blue
        self.phase = float(np.random.default_rng(seed).uniform(0.0, 2.0 * np.pi))
        self.k = 2.0 * np.pi / self.WAVELENGTH_MM
        self.v_mid = band.centre[1]

    def weights(self, u: np.ndarray, v: np.ndarray, k: int) -> np.ndarray:
        """Pigment weights (n, k) float64 at points inside the band."""
        w = np.zeros((u.size, k))
        w[:, self.ground] = 1.0
        b = self.band
        border = np.minimum(np.abs(v - (b.v0 + 7.0)), np.abs(v - (b.v1 - 7.0)))
        w = lay(w, soft_mask(1.5 - border), self.blue)
        w = lay(w, soft_mask(2.0 - np.abs(self._stem_sd(u, v))), self.green)
        w = lay(w, self._leaves(u, v), self.green)
        petals, heart = self._flowers(u, v)
        return lay(lay(w, petals, self.blue), heart, self.ground)

    def _stem(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Stem centre line v(u) and its slope dv/du, (n,) each."""
        ph = self.k * u + self.phase
        return self.v_mid + self.AMPLITUDE_MM * np.sin(ph), self.AMPLITUDE_MM * self.k * np.cos(ph)

    def _stem_sd(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Approximate signed distance (n,) from the stem's centre line, mm."""
        vc, slope = self._stem(u)
        return (v - vc) / np.sqrt(1.0 + slope * slope)

    def _flowers(self, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Five-petalled flowers inside each bend of the vine: (petal, heart) coverage (n,)."""
        j = np.round((self.k * u + self.phase - 0.5 * np.pi) / np.pi)
        uc = (0.5 * np.pi + j * np.pi - self.phase) / self.k
        crest = np.where(np.mod(j, 2.0) == 0.0, 1.0, -1.0)
        vc = self.v_mid + crest * (self.AMPLITUDE_MM - 24.0)
        x, y = u - uc, v - vc
        r = np.sqrt(x * x + y * y)
        cos5 = np.cos(5.0 * np.arctan2(y, x))
        return soft_mask(9.0 + 2.5 * cos5 - r), soft_mask(2.5 - r)

    def _leaves(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Pairs of leaves (9 x 3.5 mm) on both sides of the stem where it crosses the middle."""
        j = np.round((self.k * u + self.phase) / np.pi)
        uz = (j * np.pi - self.phase) / self.k
        _, slope = self._stem(uz)
        norm = np.sqrt(1.0 + slope * slope)
        cu, cv = 1.0 / norm, slope / norm
        cover = np.zeros(u.size)
        for side in (-1.0, 1.0):
            x = (u - uz) * cu + (v - self.v_mid) * cv
            y = -(u - uz) * cv + (v - self.v_mid) * cu - side * 7.0
            f = (x / 9.0) ** 2 + (y / 3.5) ** 2 - 1.0
            g = 2.0 * np.sqrt((x / 81.0) ** 2 + (y / 12.25) ** 2)
            cover = 1.0 - (1.0 - cover) * (1.0 - soft_mask(-f / np.maximum(g, 1e-6)))
        return cover
