"""The nominal cell: where the lights and the arm base sit, as built (design values, in one place).

Calibration measures the real values. Frames as in docs/design.md "Conventions".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

HEAD_LIGHTS = ("head-left", "head-right")
COLUMN_LIGHTS = (
    "column-upper-left",
    "column-upper-right",
    "column-lower-left",
    "column-lower-right",
)
LIGHT_NAMES = HEAD_LIGHTS + COLUMN_LIGHTS
"""The six lights of the design, in the order colour images are taken."""


@dataclass(frozen=True)
class LightPlacement:
    """A light's position and aim; ``frame`` is ``head`` or ``base``, mm. The panels are
    Lambertian emitters (``emission_exponent`` 1: cos of the angle off the aim)."""

    name: str
    frame: str
    position_mm: tuple[float, float, float]
    aim_mm: tuple[float, float, float]
    emission_exponent: float = 1.0


@dataclass(frozen=True)
class CellDesign:
    """The cell as built, like :mod:`headdriver.head_design` for the head: the arm ``base`` sits
    on the lift carriage, ``platform`` is on the floor (x along the wall, y towards it, z up)."""

    # The four column panels: a 1.2 m square, 1.0 m behind the arm base (so more than 2 m
    # from the wall at the design's ~1.05 m platform distance), centred 0.5 m above the base.
    column_square_mm: float = 1200.0
    column_behind_base_mm: float = 1000.0
    column_centre_above_base_mm: float = 500.0
    lift_travel_mm: tuple[float, float] = (300.0, 5500.0)
    base_above_carriage_mm: float = 0.0

    def T_platform_base(self, height_mm: float) -> np.ndarray:
        """(4, 4) nominal arm base to platform at lift height ``height_mm``."""
        T = np.eye(4)
        T[2, 3] = height_mm + self.base_above_carriage_mm
        return T

    def column_lights(self) -> tuple[LightPlacement, ...]:
        half = self.column_square_mm / 2
        y = -self.column_behind_base_mm
        z0 = self.column_centre_above_base_mm
        corners = {
            "upper-left": (-half, z0 + half),
            "upper-right": (half, z0 + half),
            "lower-left": (-half, z0 - half),
            "lower-right": (half, z0 - half),
        }
        return tuple(
            LightPlacement(f"column-{key}", "base", (x, y, z), (0.0, 2000.0, z0))
            for key, (x, z) in corners.items()
        )

    def head_lights(
        self, head_lights_mm: tuple[tuple[float, float, float], ...], working_distance_mm: float
    ) -> tuple[LightPlacement, ...]:
        aim = (0.0, 0.0, working_distance_mm)
        return tuple(
            LightPlacement(name, "head", pos, aim)
            for name, pos in zip(HEAD_LIGHTS, head_lights_mm, strict=True)
        )


NOMINAL_CELL = CellDesign()
