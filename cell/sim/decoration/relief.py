"""Relief elements of the wall section: gilded frame, beaded mouldings, painted band, waviness;
each one a :class:`ReliefElement`.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from cell.sim.decoration.layout import MOULDING_WIDTH_MM, CabinetLayout
from cell.sim.decoration.shapes import (
    Box,
    ValueNoise,
    fast_sin_turns,
    inset_distance,
    quintic_ramp,
    smooth_band,
    smooth_step,
)

PEARL_REACH_MM = 9.5
"""Distance from a pearl's centre beyond which it is below 1e-6 mm."""
TAIL_MARGIN_MM = 8.0
"""Margin around an element's nominal extent beyond which its tanh tails are < 1e-6 mm."""


class ReliefElement(Protocol):
    """A relief element: its support ``boxes``, a height bound and ``height(u, v)``.

    ``boxes``: its support, margins included (outside them its height is below 1e-6 mm);
    ``max_height_mm``: an upper bound of its height; ``height(u, v)``: points (n,) float64 ->
    (n,) float64, valid anywhere inside ``boxes``. Steep edges are tanh steps with width
    scales >= ``MIN_RELIEF_EDGE_MM`` (:mod:`cell.sim.decoration.shapes`).
    """

    boxes: tuple[Box, ...]
    max_height_mm: float

    def height(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Height (n,) float64 at points (n,) inside ``boxes``, mm."""
        ...


def border_strips(box: Box, width: float) -> tuple[Box, ...]:
    """Four strips ``width`` wide along the inside of ``box``'s border."""
    return (
        Box(box.u0, box.u1, box.v0, box.v0 + width),
        Box(box.u0, box.u1, box.v1 - width, box.v1),
        Box(box.u0, box.u0 + width, box.v0, box.v1),
        Box(box.u1 - width, box.u1, box.v0, box.v1),
    )


class GiltFrame:
    """Moulded frame along the section border, profile over the inset distance d (mm).

    Steep outer edge at d = 3 (10 mm), bead (d = 10, +3.5 mm), cove (d = 28, -4 mm),
    inner bead (d = 47, +2.5), fillet step (d = 52, -1) and steep inner edge at d = 57.
    """

    max_height_mm = 13.5

    def __init__(self, layout: CabinetLayout, width_mm: float) -> None:
        self.section = layout.section
        m = TAIL_MARGIN_MM
        self.boxes = border_strips(layout.section.expanded(m), width_mm + 2 * m)

    def height(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Frame height at points, (n,) float64."""
        return frame_profile(inset_distance(u, v, self.section, k=1.0))


def frame_profile(d: np.ndarray) -> np.ndarray:
    """Height of the frame profile at inset distance ``d`` (n,) -> (n,) float64, mm."""
    inner = 1.0 - smooth_step(d, 57.0, 0.8)
    plateau = (10.0 * smooth_step(d, 3.0, 0.8) - smooth_step(d, 52.0, 0.8)) * inner
    return (
        plateau
        + 3.5 * _super_gauss(d, 10.0, 3.2)
        - 4.0 * _gauss(d, 28.0, 8.0)
        + 2.5 * _super_gauss(d, 47.0, 2.5)
    )


def _gauss(x: np.ndarray, centre: float, width: float) -> np.ndarray:
    """exp(-((x - centre) / width)^2)."""
    t = (x - centre) * (1.0 / width)
    return np.exp(-(t * t))


def _super_gauss(x: np.ndarray, centre: float, width: float) -> np.ndarray:
    """exp(-((x - centre) / width)^4): a flat-topped bead with steep sides."""
    t = (x - centre) * (1.0 / width)
    t *= t
    return np.exp(-(t * t))


class BeadedMoulding:
    """A 14 mm ring just outside a panel: a 1.5 mm fillet carrying 4.5 mm pearls (9 mm pitch).

    Pearls sit on the ring's centre line, one on each corner; top at 6 mm.
    """

    max_height_mm = 6.0
    PITCH_MM = 9.0

    def __init__(self, panel: Box) -> None:
        w = MOULDING_WIDTH_MM
        self.outer = panel.expanded(w)
        self.line = panel.expanded(0.5 * w)
        self.boxes = border_strips(self.outer.expanded(TAIL_MARGIN_MM), w + 2 * TAIL_MARGIN_MM)
        lw, lh = self.line.size
        self.n_u = max(1, int(round(lw / self.PITCH_MM)))
        self.n_v = max(2, int(round(lh / self.PITCH_MM)))
        self.pitch_u, self.pitch_v = lw / self.n_u, lh / self.n_v

    def height(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Moulding height at points, (n,) float64."""
        d = inset_distance(u, v, self.outer, k=1.0)
        fillet = 1.5 * smooth_band(d, 1.0, MOULDING_WIDTH_MM - 1.0, 0.75)
        return fillet + self._pearls(u, v)

    def _pearls(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Sum of the nearest pearls on the nearest horizontal and vertical runs."""
        ln = self.line
        vc = np.where(v < ln.centre[1], ln.v0, ln.v1)
        uc = np.where(u < ln.centre[0], ln.u0, ln.u1)
        horiz = _pearl_row(u - ln.u0, v - vc, self.pitch_u, 0, self.n_u)
        vert = _pearl_row(v - ln.v0, u - uc, self.pitch_v, 1, self.n_v - 1)
        return horiz + vert


def _pearl_row(t: np.ndarray, s: np.ndarray, pitch: float, k_lo: int, k_hi: int) -> np.ndarray:
    """Pearls at t = k * pitch (k_lo <= k <= k_hi), s = 0: the two nearest summed.

    Only points with |s| < ``PEARL_REACH_MM`` are evaluated (farther, a pearl is < 1e-6 mm).
    """
    out = np.zeros_like(t)
    idx = np.flatnonzero(np.abs(s) < PEARL_REACH_MM)
    t, s = t[idx], s[idx]
    k0 = np.floor(t / pitch)
    for k in (k0, k0 + 1.0):
        ok = (k >= k_lo) & (k <= k_hi)
        out[idx] += np.where(ok, pearl((t - k * pitch) ** 2 + s * s), 0.0)
    return out


def pearl(r2: np.ndarray) -> np.ndarray:
    """A 4.5 mm high pearl with a steep edge at r = 3.4 mm; ``r2`` squared radius (mm^2)."""
    dome = 1.0 / (1.0 + 0.45 * r2 / 16.0)
    return 4.5 * dome * (1.0 - smooth_step(np.sqrt(r2), 3.4, 0.75))


class BandRelief:
    """Gentle relief (0 to 0.3 mm, ~10-25 mm features) of a matte painted band."""

    max_height_mm = 0.3
    EDGE_MM = 3.0

    def __init__(self, band: Box, seed: int) -> None:
        self.band = band
        self.boxes: tuple[Box, ...] = (band,)
        self.noise = ValueNoise(band, (25.0, 10.0), (1.0, 0.4), seed)

    def height(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Band relief at points, (n,) float64; exactly 0 on the band's border."""
        b, e = self.band, self.EDGE_MM
        win = (
            quintic_ramp(u, b.u0, b.u0 + e)
            * quintic_ramp(-u, -b.u1, -b.u1 + e)
            * quintic_ramp(v, b.v0, b.v0 + e)
            * quintic_ramp(-v, -b.v1, -b.v1 + e)
        )
        return self.max_height_mm * win * (0.5 + 0.5 * np.tanh(1.5 * self.noise.value(u, v)))


class Waviness:
    """Gentle waviness of the substrate: a few hundredths of a mm over about 100 mm (two
    oblique waves, 120 and 85 mm long, 0.025 and 0.015 mm amplitude)."""

    AMPLITUDES_MM = (0.025, 0.015)

    def __init__(self, seed: int) -> None:
        self.phase = np.random.default_rng(seed).uniform(0.0, 2.0 * np.pi, 2)

    @property
    def amplitude_mm(self) -> float:
        """Bound on |waviness|, mm."""
        return float(sum(self.AMPLITUDES_MM))

    def height(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Waviness at points, (n,) float64."""
        (a1, a2), p = self.AMPLITUDES_MM, self.phase / (2.0 * np.pi)
        w = a1 * fast_sin_turns(_linear(u, v, 0.8 / 120.0, 0.6 / 120.0, p[0]))
        w += a2 * fast_sin_turns(_linear(u, v, -0.5 / 85.0, 0.866 / 85.0, p[1]))
        return w


def _linear(u: np.ndarray, v: np.ndarray, a: float, b: float, c: float) -> np.ndarray:
    """a u + b v + c, (n,) float64 (a new array)."""
    out = u * a
    out += v * b
    out += c
    return out
