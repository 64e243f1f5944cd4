"""Where each pigment mix and finish lies on the section: :class:`MaterialSample`, painter.

Regions, later ones painted over earlier ones: red-lacquer carcass (everywhere), matte
bands, lacquer panels, gilt mouldings, gilt pilaster (shaft and rosettes), gilt frame. Gilt
is worn through to the bole (matte, vermilion + ochre) in a few seeded patches.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from cell.sim.decoration.band import BandMotifs
from cell.sim.decoration.layout import CabinetLayout
from cell.sim.decoration.motifs import LacquerPanelMotifs, noise_sd, soft_mask
from cell.sim.decoration.pilaster import SHAFT_HALF_WIDTH_MM
from cell.sim.decoration.shapes import Box, ValueNoise, inset_distance
from cell.sim.room.pigments import FINISH_INDEX, PIGMENT_INDEX

CHUNK = 1 << 16
"""Points per evaluation chunk (bounds the (n, k) float64 temporaries)."""
FRAME_EDGE_MM = 57.0
"""Inset distance of the frame's inner edge (its steep step), mm."""
WEAR_LEVEL = 1.25
"""Noise level above which gilding is worn through (about 5 % of the gilt area)."""


@dataclass(frozen=True, eq=False)
class MaterialSample:
    """``weights`` (n, k) float32 over the pigments, rows sum to 1; ``finish`` (n,) uint8."""

    weights: np.ndarray
    finish: np.ndarray


class Painter:
    """Pigment weights and finishes of a :class:`CabinetLayout` for a seed."""

    def __init__(self, layout: CabinetLayout, seeds: list[int]) -> None:
        p, self.layout, self.k = PIGMENT_INDEX, layout, len(PIGMENT_INDEX)
        red, black, ochre = p["vermilion"], p["black_lacquer"], p["gold_ochre"]
        self.panels = (
            LacquerPanelMotifs(layout.panels[0], red, black, ochre, black, seeds[0]),
            LacquerPanelMotifs(layout.panels[1], black, red, ochre, red, seeds[1]),
        )
        self.bands = tuple(
            BandMotifs(b, p["lead_white"], p["malachite"], p["azurite"], seeds[2] + i)
            for i, b in enumerate(layout.bands)
        )
        self.wear = ValueNoise(layout.section, (40.0, 9.0), (1.0, 0.5), seeds[3])
        self.bole = np.zeros(self.k)
        self.bole[[red, ochre]] = 0.55, 0.45
        self.ochre = ochre
        pil, s = layout.pilaster, SHAFT_HALF_WIDTH_MM
        self.shaft = Box(layout.pilaster_u - s, layout.pilaster_u + s, pil.v0 + 2.0, pil.v1 - 2.0)

    def sample(self, u: np.ndarray, v: np.ndarray) -> MaterialSample:
        """Materials at points (n,) float64, evaluated in chunks of ``CHUNK`` points."""
        weights = np.empty((u.size, self.k), dtype=np.float32)
        finish = np.empty(u.size, dtype=np.uint8)
        for lo in range(0, u.size, CHUNK):
            sl = slice(lo, lo + CHUNK)
            weights[sl], finish[sl] = self._sample_chunk(u[sl], v[sl])
        return MaterialSample(weights, finish)

    def _sample_chunk(self, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(weights (n, k) float64 normalised, finish (n,) uint8) for one chunk."""
        w = np.zeros((u.size, self.k))
        w[:, PIGMENT_INDEX["vermilion"]] = 1.0
        fin = np.full(u.size, FINISH_INDEX["lacquer"], dtype=np.uint8)
        motif: BandMotifs | LacquerPanelMotifs
        for motif in self.bands:
            self._paint(u, v, motif.band, motif.weights, FINISH_INDEX["matte"], w, fin)
        for motif in self.panels:
            self._paint(u, v, motif.panel, motif.weights, FINISH_INDEX["lacquer"], w, fin)
        self._gild(u, v, w, fin)
        w /= w.sum(axis=1, keepdims=True)
        return w, fin

    def _paint(
        self,
        u: np.ndarray,
        v: np.ndarray,
        box: Box,
        fn: Callable[[np.ndarray, np.ndarray, int], np.ndarray],
        finish: int,
        w: np.ndarray,
        fin: np.ndarray,
    ) -> None:
        """In place: weights ``fn(u, v, k)`` and ``finish`` on the points inside ``box``."""
        idx = np.flatnonzero(box.contains(u, v))
        if idx.size:
            w[idx] = fn(u[idx], v[idx], self.k)
            fin[idx] = finish

    def _gild(self, u: np.ndarray, v: np.ndarray, w: np.ndarray, fin: np.ndarray) -> None:
        """In place: gilt (with wear) on mouldings, pilaster and frame."""
        lay_out = self.layout
        gilt = inset_distance(u, v, lay_out.section) < FRAME_EDGE_MM
        gilt |= self.shaft.contains(u, v)
        for panel in lay_out.panels:
            gilt |= lay_out.moulding_outer(panel).contains(u, v) & ~panel.contains(u, v)
        idx = np.flatnonzero(gilt)
        if idx.size == 0:
            return
        worn = soft_mask(noise_sd(self.wear, u[idx], v[idx], WEAR_LEVEL))
        gold = np.zeros((idx.size, self.k))
        gold[:, self.ochre] = 1.0
        w[idx] = gold * (1.0 - worn)[:, None] + self.bole * worn[:, None]
        fin[idx] = np.where(worn > 0.5, FINISH_INDEX["matte"], FINISH_INDEX["gilt"])
