"""Painted motifs of the lacquer panels (chinoiserie-like) and the painting helpers the band
shares: pigment weights (n, k) float64 summing to 1, each motif laid over what is below it.
"""

from __future__ import annotations

import numpy as np

from cell.sim.decoration.shapes import Box, ValueNoise, smooth_step

EDGE_MM = 0.15
"""Width scale of painted edges (tanh), mm: about 0.3 mm from 10 % to 90 %."""


def soft_mask(sd: np.ndarray) -> np.ndarray:
    """Paint coverage for an approximate signed distance ``sd`` (mm, > 0 inside), such as
    ``f / |grad f|``: a tanh step of width scale ``EDGE_MM``."""
    return smooth_step(sd, 0.0, EDGE_MM)


def lay(weights: np.ndarray, mask: np.ndarray, pigment: int) -> np.ndarray:
    """``weights`` (n, k) with ``pigment`` painted over at coverage ``mask`` (n,) (new array):
    ``w (1 - m) + m e_pigment``."""
    out = weights * (1.0 - mask)[:, None]
    out[:, pigment] += mask
    return out


def noise_sd(noise: ValueNoise, u: np.ndarray, v: np.ndarray, level: float) -> np.ndarray:
    """Approximate signed distance (mm) to the level set ``noise = level``, > 0 above it."""
    n, gu, gv = noise.value_grad(u, v)
    return (n - level) / np.maximum(np.sqrt(gu * gu + gv * gv), 1e-6)


class Scroll:
    """An Archimedean spiral stroke: centre, pitch (mm per turn), turns, half width, sense."""

    def __init__(self, rng: np.random.Generator, area: Box) -> None:
        self.uc = rng.uniform(area.u0, area.u1)
        self.vc = rng.uniform(area.v0, area.v1)
        self.pitch = rng.uniform(4.0, 7.0)
        self.turns = rng.uniform(2.0, 3.5)
        self.half_width = rng.uniform(0.5, 0.9)
        self.sense = rng.choice((-1.0, 1.0))
        self.start = rng.uniform(0.0, 2.0 * np.pi)
        r = self.pitch * self.turns + 2.0
        self.box = Box(self.uc - r, self.uc + r, self.vc - r, self.vc + r)

    def coverage(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Paint coverage (n,) of the stroke at points inside ``self.box``."""
        x, y = u - self.uc, v - self.vc
        r = np.sqrt(x * x + y * y)
        turn = np.mod(self.sense * np.arctan2(y, x) - self.start, 2.0 * np.pi) / (2.0 * np.pi)
        m = np.clip(np.round(r / self.pitch - turn), 0.0, np.floor(self.turns))
        dist = np.abs(r - self.pitch * (m + turn))
        inner = np.minimum(r - 0.5, self.pitch * self.turns - r)
        return soft_mask(self.half_width - dist) * soft_mask(inner)


class LacquerPanelMotifs:
    """Gold-ochre clouds and scrolls with ``detail`` line work on a ``base`` lacquer ground."""

    def __init__(self, panel: Box, base: int, age: int, motif: int, detail: int, seed: int) -> None:
        self.panel, self.base, self.age, self.motif, self.detail = panel, base, age, motif, detail
        self.clouds = ValueNoise(panel, (70.0, 25.0), (1.0, 0.45), seed)
        self.lines = ValueNoise(panel, (16.0, 7.0), (1.0, 0.4), seed + 1)
        self.ageing = ValueNoise(panel, (90.0,), (1.0,), seed + 2)
        rng = np.random.default_rng(seed + 3)
        self.scrolls = tuple(Scroll(rng, panel.expanded(-40.0)) for _ in range(10))

    def weights(self, u: np.ndarray, v: np.ndarray, k: int) -> np.ndarray:
        """Pigment weights (n, k) float64 at points inside the panel."""
        w = np.zeros((u.size, k))
        alpha = 0.06 * (1.0 + np.clip(self.ageing.value(u, v), -1.0, 1.0))
        w[:, self.base], w[:, self.age] = 1.0 - alpha, alpha
        gold = soft_mask(noise_sd(self.clouds, u, v, 0.35))
        gold = 1.0 - (1.0 - gold) * (1.0 - self._scrolls(u, v))
        w = lay(w, gold, self.motif)
        on_gold = np.flatnonzero(gold > 1e-6)
        line = np.zeros(u.size)
        sd = noise_sd(self.lines, u[on_gold], v[on_gold], 0.0)
        line[on_gold] = soft_mask(0.35 - np.abs(sd)) * gold[on_gold]
        return lay(w, line, self.detail)

    def _scrolls(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Union of the scroll strokes' coverage (n,)."""
        cover = np.zeros(u.size)
        for s in self.scrolls:
            idx = np.flatnonzero(s.box.contains(u, v))
            if idx.size:
                c = s.coverage(u[idx], v[idx])
                cover[idx] = 1.0 - (1.0 - cover[idx]) * (1.0 - c)
        return cover
