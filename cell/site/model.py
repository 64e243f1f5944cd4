"""Site files as data: the room's walls and sections, platform positions, lift heights, head
settings. A site file is TOML (``sites/*.toml``, schema 1: docs/site-files.md); the ``room`` frame
is the site's own, z up.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from cell.design import LIGHT_NAMES
from cell.site.schema import UnknownSiteName

SCHEMA_VERSION = 1
DEFAULT_LIFT_HEIGHTS_MM = (500.0, 1500.0, 2500.0)
MAX_LIFT_MM = 5500.0
"""The extended lift set-up's top (docs/design.md "The cell"), for ceilings."""


@dataclass(frozen=True)
class PlatformSpot:
    """Where the platform stands: for a wall, ``along_mm`` its u axis and ``distance_mm`` out
    from it, facing it; for a ceiling, ``floor_mm`` (x, y) on the floor, its y axis (the arm's
    forward) ``heading_deg`` from the room's x axis."""

    name: str
    along_mm: float = 0.0
    distance_mm: float = 0.0
    floor_mm: tuple[float, float] | None = None
    heading_deg: float = 90.0


@dataclass(frozen=True)
class Section:
    """A rectangle of a wall: ``u_mm`` and ``v_mm`` (start, end) in its (s, t) wall coordinates."""

    name: str
    wall: str
    u_mm: tuple[float, float]
    v_mm: tuple[float, float]
    lift_heights_mm: tuple[float, ...]
    platform_positions: tuple[PlatformSpot, ...]
    relief_mm: float = 30.0
    decoration: str | None = None
    seed: int = 0

    @property
    def size_mm(self) -> tuple[float, float]:
        return self.u_mm[1] - self.u_mm[0], self.v_mm[1] - self.v_mm[0]


@dataclass(frozen=True)
class Wall:
    """A wall (or ceiling) rectangle ``origin_mm + s * u_axis + t * v_axis``, room frame, with
    ``0 <= s <= width_mm``, ``0 <= t <= height_mm``; its normal ``u_axis x v_axis`` points into
    the room."""

    name: str
    origin_mm: np.ndarray
    u_axis: np.ndarray
    v_axis: np.ndarray
    width_mm: float
    height_mm: float
    sections: tuple[Section, ...] = ()
    kind: str = "wall"
    """"wall" or "ceiling" (horizontal axes, normal down; scanned from the extended lift)."""

    @property
    def normal(self) -> np.ndarray:
        """(3,) unit normal into the room, room frame."""
        return np.cross(self.u_axis, self.v_axis)

    @property
    def T_room_wall(self) -> np.ndarray:
        """(4, 4) wall frame (x = u, y = v, z = normal, origin at the wall's corner) to room."""
        T = np.eye(4)
        T[:3, :3] = np.stack([self.u_axis, self.v_axis, self.normal], axis=1)
        T[:3, 3] = self.origin_mm
        return T

    def T_room_section(self, section: Section) -> np.ndarray:
        """(4, 4) section frame (wall axes, origin at the section's lower-left corner) to room."""
        T = self.T_room_wall.copy()
        T[:3, 3] = self.origin_mm + section.u_mm[0] * self.u_axis + section.v_mm[0] * self.v_axis
        return T

    def T_room_platform(self, spot: PlatformSpot) -> np.ndarray:
        """(4, 4) nominal platform frame at ``spot`` to room (floor at room z = 0): its origin on
        the floor under the arm base, z up, y towards the wall (x along it), or for a ceiling's
        ``floor_mm`` spot y along ``heading_deg``."""
        if spot.floor_mm is not None:
            heading = np.radians(spot.heading_deg)
            forward = np.array([np.cos(heading), np.sin(heading), 0.0])
            T = np.eye(4)
            T[:3, :3] = np.stack(
                [np.cross(forward, [0.0, 0.0, 1.0]), forward, [0.0, 0.0, 1.0]], axis=1
            )
            T[:3, 3] = [spot.floor_mm[0], spot.floor_mm[1], 0.0]
            return T
        up = np.array([0.0, 0.0, 1.0])
        toward_wall = -self.normal
        x_axis = np.cross(toward_wall, up)
        T = np.eye(4)
        T[:3, :3] = np.stack([x_axis, toward_wall, up], axis=1)
        foot = self.origin_mm + spot.along_mm * self.u_axis + spot.distance_mm * self.normal
        T[:3, 3] = [foot[0], foot[1], 0.0]
        return T


@dataclass(frozen=True)
class HeadSettings:
    exposures_ms: tuple[float, ...] = (50.0, 200.0, 500.0)
    phase_steps: int = 6
    period_px: int = 16
    complementary: bool = True
    colour_exposures_ms: tuple[float, ...] = (150.0, 600.0)


@dataclass(frozen=True)
class LightSettings:
    """``colour``: the cell's lights each measurement takes a colour image under, in the
    design's order (default all six). A site may leave some out (a light that glares on a
    gilded ceiling, a light-sensitive surface); colour calibration, the colour check and runs
    then use the same lights, and at least three stay (lightness is the median after the
    brightest and darkest image are rejected)."""

    colour: tuple[str, ...] = LIGHT_NAMES


@dataclass(frozen=True)
class SafetySettings:
    clearance_mm: float = 150.0


@dataclass(frozen=True)
class Site:
    name: str
    path: str
    walls: tuple[Wall, ...]
    head: HeadSettings = field(default_factory=HeadSettings)
    safety: SafetySettings = field(default_factory=SafetySettings)
    ceilings: tuple[Wall, ...] = ()
    lights: LightSettings = field(default_factory=LightSettings)

    @property
    def planes(self) -> tuple[Wall, ...]:
        """Every wall and ceiling: what is planned, and what the arm keeps clear of."""
        return self.walls + self.ceilings

    def wall(self, name: str) -> Wall:
        for wall in self.walls:
            if wall.name == name:
                return wall
        raise UnknownSiteName(
            f"{self.path}: no wall named {name!r} (walls: {', '.join(w.name for w in self.walls)})"
        )

    def section(self, name: str) -> tuple[Wall, Section]:
        for wall in self.planes:
            for section in wall.sections:
                if section.name == name:
                    return wall, section
        names = [s.name for w in self.planes for s in w.sections]
        raise UnknownSiteName(
            f"{self.path}: no section named {name!r} (sections: {', '.join(names)})"
        )
