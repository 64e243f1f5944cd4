"""Procedural decoration of one wall section of the virtual room: relief, cracks, materials.

The surface the simulator treats as exact is ``height = macro_height + crack_height`` of
:class:`Decoration`.
"""

from __future__ import annotations

import numpy as np

from cell.sim.decoration.craquelure import Craquelure
from cell.sim.decoration.layout import FRAME_WIDTH_MM, CabinetLayout, cabinet_layout
from cell.sim.decoration.materials import MaterialSample, Painter
from cell.sim.decoration.pilaster import Pilaster
from cell.sim.decoration.regions import RegionIndex
from cell.sim.decoration.relief import (
    BandRelief,
    BeadedMoulding,
    GiltFrame,
    ReliefElement,
    Waviness,
)
from cell.sim.room.pigments import Finish, Pigment, historic_finishes, historic_pigments

__all__ = ["Decoration", "MaterialSample"]

CHUNK = 1 << 18
"""Points per evaluation chunk: keeps temporaries in cache (faster than whole arrays)."""
GRADIENT_STEP_MM = 1e-3
"""Central-difference step of :meth:`Decoration.macro_gradient` (error about 1e-6)."""


def _sub_seed(seed: int, k: int) -> int:
    """A deterministic, well-mixed seed for component ``k`` of decoration ``seed``."""
    return int(np.random.SeedSequence([seed, k]).generate_state(1)[0])


def _points(u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inputs as flat float64 arrays (copies only where needed; inputs never modified)."""
    u = np.asarray(u, dtype=np.float64).ravel()
    v = np.asarray(v, dtype=np.float64).ravel()
    if u.shape != v.shape:
        raise ValueError(f"u and v must have the same size, got {u.size} and {v.size}")
    return u, v


class Decoration:
    """One decorated wall section. Use :meth:`demo_cabinet` to build one.

    Section coordinates: u to the right (0..width), v up (0..height), height h along the wall
    normal towards the room, all in mm (:mod:`cell.sim.decoration.layout` says where each
    element lies). ``macro_height`` is smooth (edges are tanh steps with width scale
    >= 0.75 mm, so a 0.2 mm bicubic-spline raster reproduces it to about a micrometre);
    ``crack_height`` carries the fine craquelure of the lacquer panels (0.1 mm wide,
    0.05 mm deep grooves) with its analytic gradient, for renderers to add on top of a
    rasterised macro relief.
    """

    def __init__(self, layout: CabinetLayout, seed: int) -> None:
        self.seed, self.layout = int(seed), layout
        self.pigments: tuple[Pigment, ...] = historic_pigments()
        self.finishes: tuple[Finish, ...] = historic_finishes()
        self.waviness = Waviness(_sub_seed(seed, 0))
        bands = [BandRelief(b, _sub_seed(seed, 10 + i)) for i, b in enumerate(layout.bands)]
        self.elements: tuple[ReliefElement, ...] = (
            GiltFrame(layout, FRAME_WIDTH_MM),
            Pilaster(layout),
            *[BeadedMoulding(p) for p in layout.panels],
            *bands,
        )
        self._index = RegionIndex([e.boxes for e in self.elements], layout.section)
        self.craquelure = Craquelure(layout.panels, layout.section, _sub_seed(seed, 1))
        self._painter = Painter(layout, [_sub_seed(seed, 20 + i) for i in range(4)])

    @classmethod
    def demo_cabinet(
        cls, seed: int, *, width_mm: float = 1200.0, height_mm: float = 1000.0
    ) -> Decoration:
        """The demo cabinet section (default 1200 x 1000 mm) for ``seed``."""
        return cls(cabinet_layout(width_mm, height_mm), seed)

    @property
    def size_mm(self) -> tuple[float, float]:
        """(width, height) of the section, mm."""
        return self.layout.width, self.layout.height

    @property
    def relief_envelope_mm(self) -> float:
        """Upper bound of the height above the base plane (elements do not stack), mm."""
        return max(e.max_height_mm for e in self.elements) + self.waviness.amplitude_mm

    @property
    def lowest_mm(self) -> float:
        """Lower bound of the height (substrate waviness plus crack depth), mm (negative)."""
        return -self.waviness.amplitude_mm - self.craquelure.depth

    def macro_height(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Smooth relief at points u, v (n,) -> (n,) float64, mm."""
        u, v = _points(u, v)
        h = np.empty(u.size)
        for lo in range(0, u.size, CHUNK):
            h[lo : lo + CHUNK] = self._macro_chunk(u[lo : lo + CHUNK], v[lo : lo + CHUNK])
        return h

    def _macro_chunk(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """:meth:`macro_height` of one cache-sized chunk of points."""
        h = self.waviness.height(u, v)
        codes = self._index.codes(u, v)
        for bit, element in enumerate(self.elements):
            idx = self._index.members(codes, bit)
            if idx.size:
                h[idx] += element.height(u[idx], v[idx])
        return h

    def macro_gradient(self, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(dh/du, dh/dv) of :meth:`macro_height`, (n,) float64 each (central differences)."""
        u, v = _points(u, v)
        e = GRADIENT_STEP_MM
        hs = self.macro_height(
            np.concatenate([u + e, u - e, u, u]), np.concatenate([v, v, v + e, v - e])
        ).reshape(4, -1)
        return (hs[0] - hs[1]) / (2 * e), (hs[2] - hs[3]) / (2 * e)

    def crack_height(
        self, u: np.ndarray, v: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Craquelure (h, dh/du, dh/dv), each (n,) float64; zero outside the lacquer panels."""
        return self.craquelure.evaluate(*_points(u, v))

    def height(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The exact surface: macro relief plus cracks, (n,) float64, mm."""
        return self.macro_height(u, v) + self.crack_height(u, v)[0]

    def materials(self, u: np.ndarray, v: np.ndarray) -> MaterialSample:
        """Pigment weights (n, k) float32 over :attr:`pigments` and finish indices (n,) uint8."""
        return self._painter.sample(*_points(u, v))
