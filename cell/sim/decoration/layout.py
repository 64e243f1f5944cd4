"""Layout of the demo cabinet wall section: where each decorative element lies, in section
coordinates (u to the right, v up, mm); :func:`cabinet_layout` tabulates the default section.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cell.sim.decoration.shapes import Box

FRAME_WIDTH_MM = 60.0
PILASTER_WIDTH_MM = 60.0
MOULDING_WIDTH_MM = 14.0
ROSETTE_SPACING_MM = 175.0


@dataclass(frozen=True)
class CabinetLayout:
    """Rectangles of the elements of one section: u to the right (0..width), v up
    (0..height), mm."""

    width: float
    height: float
    section: Box
    frame_inner: Box
    pilaster: Box
    bands: tuple[Box, ...]
    panels: tuple[Box, ...]
    rosette_v: tuple[float, ...]

    @property
    def pilaster_u(self) -> float:
        """u of the pilaster's axis, mm."""
        return self.pilaster.centre[0]

    def moulding_outer(self, panel: Box) -> Box:
        """Outer rectangle of the beaded moulding around ``panel``."""
        return panel.expanded(MOULDING_WIDTH_MM)


def cabinet_layout(width_mm: float = 1200.0, height_mm: float = 1000.0) -> CabinetLayout:
    """The layout for a ``width_mm`` x ``height_mm`` section (at least 700 x 600 mm).

    For the default 1200 x 1000 mm section:

    =====================  ==================================================
    element                rectangle (u0, u1) x (v0, v1), mm
    =====================  ==================================================
    gilded frame           border strip 60 mm wide: d < 60 from the section edge
    painted band (matte)   (60, 570) x (80, 200) and (630, 1140) x (80, 200)
    pilaster (gilt)        (570, 630) x (60, 940), shaft |u - 600| < 27
    rosettes on pilaster   centres u = 600, v = 150, 325, 500, 675, 850; radius 24
    left red panel         (80, 550) x (225, 915)   (470 x 690)
    right black panel      (650, 1120) x (225, 915)
    beaded mouldings       14 mm rings just outside each panel
    =====================  ==================================================

    Between elements the carcass is red lacquer at height 0.
    """
    if width_mm < 700.0 or height_mm < 600.0:
        raise ValueError(f"section {width_mm} x {height_mm} mm too small; need >= 700 x 600 mm")
    w, h, f = float(width_mm), float(height_mm), FRAME_WIDTH_MM
    uc, half = 0.5 * w, 0.5 * PILASTER_WIDTH_MM
    pilaster = Box(uc - half, uc + half, f, h - f)
    bands = (Box(f, uc - half, 80.0, 200.0), Box(uc + half, w - f, 80.0, 200.0))
    panels = (Box(80.0, uc - 50.0, 225.0, h - 85.0), Box(uc + 50.0, w - 80.0, 225.0, h - 85.0))
    n_ros = max(1, int(round((h - 300.0) / ROSETTE_SPACING_MM)) + 1)
    ros = tuple(float(x) for x in np.linspace(150.0, h - 150.0, n_ros))
    return CabinetLayout(
        w, h, Box(0.0, w, 0.0, h), Box(f, w - f, f, h - f), pilaster, bands, panels, ros
    )
