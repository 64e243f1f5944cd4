"""The carved, gilded central pilaster with its fluting and rosettes, whose bosses are the
highest point of the section (15 mm above the wall).
"""

from __future__ import annotations

import numpy as np

from cell.sim.decoration.layout import CabinetLayout
from cell.sim.decoration.relief import TAIL_MARGIN_MM
from cell.sim.decoration.shapes import Box, smooth_band, smooth_step

SHAFT_HALF_WIDTH_MM = 27.0
SHAFT_HEIGHT_MM = 3.0
ROSETTE_RADIUS_MM = 24.0
FLUTE_OFFSETS_MM = (-13.0, 0.0, 13.0)


class Pilaster:
    """Relief element (see :class:`cell.sim.decoration.relief.ReliefElement`).

    Shaft: 54 mm wide, 3 mm high, steep sides, three shallow flutes (1.2 mm) between the
    rosettes.
    """

    max_height_mm = 15.0

    def __init__(self, layout: CabinetLayout) -> None:
        p = layout.pilaster
        self.uc = layout.pilaster_u
        self.v0, self.v1 = p.v0 + 2.0, p.v1 - 2.0
        self.rosette_v = layout.rosette_v
        m = TAIL_MARGIN_MM
        self.boxes: tuple[Box, ...] = (
            Box(
                self.uc - SHAFT_HALF_WIDTH_MM - m,
                self.uc + SHAFT_HALF_WIDTH_MM + m,
                self.v0 - m,
                self.v1 + m,
            ),
        )
        self.rosettes = tuple(
            Rosette(self.uc, vr, turn=i % 2) for i, vr in enumerate(layout.rosette_v)
        )

    def height(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Pilaster height at points, (n,) float64."""
        s = u - self.uc
        shaft = (
            SHAFT_HEIGHT_MM
            * smooth_band(s, -SHAFT_HALF_WIDTH_MM, SHAFT_HALF_WIDTH_MM, 0.8)
            * smooth_band(v, self.v0, self.v1, 0.8)
        )
        h = shaft + self._flutes(s, v)
        for ros in self.rosettes:
            idx = np.flatnonzero(ros.box.contains(u, v))
            if idx.size:
                h[idx] += ros.height(u[idx], v[idx])
        return h

    def _nearest_rosette_v(self, v: np.ndarray) -> np.ndarray:
        """v (n,) of the nearest rosette centre (rosettes are evenly spaced)."""
        ros = self.rosette_v
        if len(ros) == 1:
            return np.full_like(v, ros[0])
        step = (ros[-1] - ros[0]) / (len(ros) - 1)
        return ros[0] + step * np.clip(np.rint((v - ros[0]) / step), 0, len(ros) - 1)

    def _flutes(self, s: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Flutes (negative, 1.2 mm deep), interrupted around rosettes and at the ends."""
        along = smooth_band(v, self.v0 + 33.0, self.v1 - 33.0, 2.0)
        along *= 1.0 - smooth_band(v - self._nearest_rosette_v(v), -34.0, 34.0, 2.0)
        across = sum(np.exp(-np.square((s - o) * (1.0 / 3.5))) for o in FLUTE_OFFSETS_MM)
        return -1.2 * along * across


class Rosette:
    """Carved rosette centred at (uc, vc); ``turn`` 1 rotates its petals by 22.5 degrees.

    Radius 24 mm: a 2.5 mm disc, eight elliptical petals (5 mm, steep edges) and a central boss
    rising to 15 mm above the wall.
    """

    PETALS = 8
    PETAL_CENTRE_MM, PETAL_A_MM, PETAL_B_MM = 16.0, 9.0, 4.5

    def __init__(self, uc: float, vc: float, turn: int = 0) -> None:
        self.uc, self.vc = uc, vc
        r = ROSETTE_RADIUS_MM + TAIL_MARGIN_MM
        self.box = Box(uc - r, uc + r, vc - r, vc + r)
        ang = (np.arange(self.PETALS) + 0.5 * turn) * (2.0 * np.pi / self.PETALS)
        self.cos, self.sin = np.cos(ang)[:, None], np.sin(ang)[:, None]

    def height(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Rosette height above the shaft at points, (n,) float64."""
        x, y = u - self.uc, v - self.vc
        r = np.sqrt(x * x + y * y)
        disc = 2.5 * (1.0 - smooth_step(r, ROSETTE_RADIUS_MM, 0.8))
        boss = 9.5 / (1.0 + (0.4 / 49.0) * (x * x + y * y)) * (1.0 - smooth_step(r, 6.5, 0.75))
        return disc + boss + self._petals(x, y)

    def _petals(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Eight elliptical petals (all at once, (8, n) arrays): 5 mm domes with steep edges."""
        a, b = self.PETAL_A_MM, self.PETAL_B_MM
        xa = (x * self.cos + y * self.sin - self.PETAL_CENTRE_MM) * (1.0 / a)
        yb = (y * self.cos - x * self.sin) * (1.0 / b)
        f = xa * xa + yb * yb - 1.0
        grad = 2.0 * np.sqrt(np.square(xa * (1.0 / a)) + np.square(yb * (1.0 / b)))
        sd = f / np.maximum(grad, 1e-3)
        dome = 5.0 / (1.0 + 0.2 * xa * xa + 0.25 * yb * yb)
        return (dome * (1.0 - smooth_step(sd, 0.0, 0.8))).sum(axis=0)
