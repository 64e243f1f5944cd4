"""A coarse lookup grid telling which elements' support boxes may contain a point: one gather
per point instead of a bounding-box test per element.
"""

from __future__ import annotations

import numpy as np

from cell.sim.decoration.shapes import Box


class RegionIndex:
    """Bit masks (up to 32 elements) over a grid covering ``section`` plus a margin.

    Each grid cell (``cell_mm``) holds a bit mask of the elements whose boxes touch it.
    Elements are then evaluated on the points carrying their bit only (a superset of their
    boxes, at most one cell larger).
    """

    def __init__(
        self, supports: list[tuple[Box, ...]], section: Box, cell_mm: float = 10.0
    ) -> None:
        if len(supports) > 32:
            raise ValueError(f"at most 32 elements, got {len(supports)}")
        self.cell = cell_mm
        self.origin = (section.u0 - 2 * cell_mm, section.v0 - 2 * cell_mm)
        self.nx = int(np.ceil((section.u1 - section.u0) / cell_mm)) + 4
        self.ny = int(np.ceil((section.v1 - section.v0) / cell_mm)) + 4
        self.dtype = np.uint8 if len(supports) <= 8 else np.uint32
        self.grid = np.zeros((self.ny, self.nx), dtype=self.dtype)
        for bit, boxes in enumerate(supports):
            for box in boxes:
                self._mark(box, self.dtype(1 << bit))

    def _mark(self, box: Box, bit: np.integer) -> None:
        """Set ``bit`` in every grid cell touching ``box``."""
        i0, j0 = self._cell_of(box.u0, box.v0)
        i1, j1 = self._cell_of(box.u1, box.v1)
        self.grid[j0 : j1 + 1, i0 : i1 + 1] |= bit

    def _cell_of(self, u: float, v: float) -> tuple[int, int]:
        """Clamped grid (column, row) of one point."""
        i = int(np.clip(np.floor((u - self.origin[0]) / self.cell), 0, self.nx - 1))
        j = int(np.clip(np.floor((v - self.origin[1]) / self.cell), 0, self.ny - 1))
        return i, j

    def codes(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Bit mask (n,) uint8 (uint32 past 8 elements) of the elements that may cover each
        point."""
        i = (u - self.origin[0]) * (1.0 / self.cell)
        j = (v - self.origin[1]) * (1.0 / self.cell)
        np.minimum(np.maximum(i, 0.0, out=i), self.nx - 1, out=i)
        np.minimum(np.maximum(j, 0.0, out=j), self.ny - 1, out=j)
        return np.take(self.grid.ravel(), j.astype(np.intp) * self.nx + i.astype(np.intp))

    def members(self, codes: np.ndarray, bit: int) -> np.ndarray:
        """Indices (m,) intp of the points whose code has ``bit`` set."""
        return np.flatnonzero((codes & self.dtype(1 << bit)) != 0)  # a bool mask is faster
