"""Craquelure of aged lacquer: fine grooves along the edges of a jittered-grid Voronoi network,
height and gradient evaluated exactly in one compiled pass per point (numba).
"""

from __future__ import annotations

import numba
import numpy as np

from cell.sim.decoration.shapes import Box

CUTOFF_SIGMAS = 3.35
"""The groove is cut to 0 beyond this many ``s`` from the edge (0.2 mm for 0.1 mm wide
grooves; there it is 7e-7 mm for 0.05 mm deep ones)."""


class Craquelure:
    """Crack network on ``panels`` (boxes); zero outside them, faded in over ``fade_mm``.

    Groove profile across an edge: ``-depth * exp(-(e / s)^2)`` with ``e`` the distance to the
    nearest Voronoi edge (the bisector of the nearest site and a neighbour) and ``s`` set from
    the full width at half depth ``width_mm``; it is cut to 0 beyond ``CUTOFF_SIGMAS * s``
    (where it is < 1e-6 mm). Sites: one per grid cell (``cell_mm``), jittered within the
    central 80 % of the cell, so cells are about 3-8 mm across. Only the 3 x 3 neighbouring
    grid cells are searched (O(n)).
    """

    def __init__(
        self,
        panels: tuple[Box, ...],
        section: Box,
        seed: int,
        *,
        cell_mm: float = 5.0,
        depth_mm: float = 0.05,
        width_mm: float = 0.1,
        fade_mm: float = 2.0,
    ) -> None:
        self.panels, self.cell, self.depth, self.fade = panels, cell_mm, depth_mm, fade_mm
        self.sigma = width_mm / (2.0 * np.sqrt(np.log(2.0)))
        self.cutoff = CUTOFF_SIGMAS * self.sigma
        rng = np.random.default_rng(seed)
        self.nx = int(np.ceil(section.u1 / cell_mm)) + 3
        ny = int(np.ceil(section.v1 / cell_mm)) + 3
        jx, jy = rng.uniform(0.1, 0.9, (2, ny, self.nx))
        gx, gy = np.meshgrid(np.arange(self.nx) - 1.0, np.arange(ny) - 1.0)
        self.site_u = ((gx + jx) * cell_mm).ravel()
        self.site_v = ((gy + jy) * cell_mm).ravel()

    def evaluate(self, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(h, dh/du, dh/dv), each (n,) float64, for points (n,) float64 (mm)."""
        u = np.ascontiguousarray(u, dtype=np.float64).ravel()
        v = np.ascontiguousarray(v, dtype=np.float64).ravel()
        out = (np.zeros(u.size), np.zeros(u.size), np.zeros(u.size))
        panels = np.array(
            [[p.u0, p.u1, p.v0, p.v1] for p in self.panels], dtype=np.float64
        ).reshape(-1, 4)
        _grooves(
            u,
            v,
            self.site_u,
            self.site_v,
            self.nx,
            self.cell,
            panels,
            self.depth,
            self.sigma,
            self.cutoff,
            self.fade,
            *out,
        )
        return out


@numba.njit(fastmath=False, cache=True, inline="always")
def _ramp(x: float, lo: float, hi: float) -> tuple[float, float]:  # pragma: no cover - compiled
    """C2 quintic ramp 0 -> 1 over [lo, hi] and its derivative."""
    t = min(max((x - lo) / (hi - lo), 0.0), 1.0)
    s = t * (t - 1.0)
    return t * t * t * (t * (6.0 * t - 15.0) + 10.0), 30.0 * s * s / (hi - lo)


@numba.njit(fastmath=False, cache=True, inline="always")
def _window(x: float, lo: float, hi: float, fade: float) -> tuple[float, float]:  # pragma: no cover
    """Window rising over ``fade`` inside both ends of [lo, hi], and its derivative."""
    a, da = _ramp(x, lo, lo + fade)
    b, db = _ramp(-x, -hi, -hi + fade)
    return a * b, da * b - a * db


@numba.njit(parallel=True, fastmath=False, cache=True)
def _grooves(
    u: np.ndarray,
    v: np.ndarray,
    site_u: np.ndarray,
    site_v: np.ndarray,
    nx: int,
    cell: float,
    panels: np.ndarray,
    depth: float,
    sigma: float,
    cutoff: float,
    fade: float,
    h: np.ndarray,
    hu: np.ndarray,
    hv: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """Groove height and gradient of every point into h, hu, hv (see :class:`Craquelure`)."""
    for i in numba.prange(u.size):
        p = -1
        for k in range(panels.shape[0]):
            if panels[k, 0] <= u[i] <= panels[k, 1] and panels[k, 2] <= v[i] <= panels[k, 3]:
                p = k
                break
        if p < 0:
            continue
        base = (int(np.floor(v[i] / cell)) + 1) * nx + int(np.floor(u[i] / cell)) + 1
        best, f1 = 0, np.inf
        d2 = np.empty(9)
        for k in range(9):
            j = base + (k // 3 - 1) * nx + (k % 3 - 1)
            d2[k] = (site_u[j] - u[i]) ** 2 + (site_v[j] - v[i]) ** 2
            if d2[k] < f1:
                best, f1 = k, d2[k]
        s1 = base + (best // 3 - 1) * nx + (best % 3 - 1)
        e, au, av = np.inf, 0.0, 0.0
        for k in range(9):
            if k == best:
                continue
            j = base + (k // 3 - 1) * nx + (k % 3 - 1)
            tu, tv = site_u[j] - site_u[s1], site_v[j] - site_v[s1]
            ej = (d2[k] - f1) / (2.0 * np.sqrt(tu * tu + tv * tv))
            if ej < e:
                e, au, av = ej, tu, tv
        if e >= cutoff:
            continue
        g = -depth * np.exp(-((e / sigma) ** 2))
        slope = g * (2.0 * e / sigma**2) / np.sqrt(au * au + av * av)
        gu, gv = slope * au, slope * av
        wu, dwu = _window(u[i], panels[p, 0], panels[p, 1], fade)
        wv, dwv = _window(v[i], panels[p, 2], panels[p, 3], fade)
        h[i] = g * wu * wv
        hu[i] = gu * wu * wv + g * dwu * wv
        hv[i] = gv * wu * wv + g * wu * dwv
