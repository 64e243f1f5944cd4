"""Site files: the room's walls and sections, platform positions, lift heights, head settings.

A site file is TOML (``sites/*.toml``, schema 1). Frames: the ``room`` frame is the site's
own (z up); a wall is a rectangle ``origin_mm + s * u_axis + t * v_axis`` with
``0 <= s <= width_mm``, ``0 <= t <= height_mm``, its normal ``u_axis x v_axis`` pointing into
the room. A section is a rectangle of a wall in those (s, t) wall coordinates. A platform
position stands ``distance_mm`` in front of the wall at ``along_mm``; the ``platform`` frame has
x along the wall, y towards the wall, z up, its origin on the floor under the arm base.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from cell.cell_design import LIGHT_NAMES
from cell.site_schema import Fields, SiteFileError

SCHEMA_VERSION = 1
DEFAULT_LIFT_HEIGHTS_MM = (500.0, 1500.0, 2500.0)
MAX_LIFT_MM = 5500.0
"""The extended lift set-up's top (DESIGN.md), for ceilings."""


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
        """(4, 4) nominal platform frame at ``spot`` to room (floor at room z = 0)."""
        if spot.floor_mm is not None:
            heading = np.radians(spot.heading_deg)
            forward = np.array([np.cos(heading), np.sin(heading), 0.0])
            T = np.eye(4)
            T[:3, :3] = np.stack([np.cross(forward, [0.0, 0.0, 1.0]), forward, [0.0, 0.0, 1.0]], axis=1)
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
        raise KeyError(f"{self.path}: no wall named {name!r} (walls: {', '.join(w.name for w in self.walls)})")

    def section(self, name: str) -> tuple[Wall, Section]:
        for wall in self.planes:
            for section in wall.sections:
                if section.name == name:
                    return wall, section
        names = [s.name for w in self.planes for s in w.sections]
        raise KeyError(f"{self.path}: no section named {name!r} (sections: {', '.join(names)})")


def load_site(path: Path | str) -> Site:
    """Read and validate a site file; raise :class:`SiteFileError` naming file and field."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise SiteFileError(path, "(file)", "does not exist; site files live in sites/") from None
    except tomllib.TOMLDecodeError as exc:
        raise SiteFileError(path, "(syntax)", f"is not valid TOML: {exc}") from None
    return _parse_site(Fields(path, "", data), path)


def _parse_site(top: Fields, path: Path) -> Site:
    schema = top.integer("schema")
    if schema != SCHEMA_VERSION:
        raise top.error("schema", f"must be {SCHEMA_VERSION} (this scancell reads schema {SCHEMA_VERSION}), got {schema}")
    name = top.text("name")
    walls = tuple(_parse_wall(w) for w in top.table_list("walls"))
    ceilings = tuple(_parse_ceiling(c) for c in top.table_list("ceilings", required=False))
    _require_unique(top, "walls and ceilings", [w.name for w in walls + ceilings])
    _require_unique(top, "walls[*].sections and ceilings[*].sections", [s.name for w in walls + ceilings for s in w.sections])
    site = Site(name, str(path), walls, _parse_head(top.sub("head")), _parse_safety(top.sub("safety")), ceilings,
                _parse_lights(top.sub("lights")))
    top.reject_unknown()
    return site


def _parse_wall(fields: Fields, kind: str = "wall") -> Wall:
    name = fields.text("name")
    u_axis, v_axis = fields.unit_vector("u_axis"), fields.unit_vector("v_axis")
    if abs(float(u_axis @ v_axis)) > 1e-6:
        raise fields.error("v_axis", "must be perpendicular to u_axis")
    if kind == "ceiling" and (abs(u_axis[2]) > 1e-6 or abs(v_axis[2]) > 1e-6 or np.cross(u_axis, v_axis)[2] > 0):
        raise fields.error("v_axis", "a ceiling's u_axis and v_axis must be horizontal, with u x v pointing down into the room "
                                     f"(got u {u_axis.tolist()}, v {v_axis.tolist()}: swap or negate v_axis)")
    width, height = fields.number("width_mm", low=1.0), fields.number("height_mm", low=1.0)
    origin = np.array(fields.numbers("origin_mm", 3))
    wall = Wall(name, origin, u_axis, v_axis, width, height, kind=kind)
    sections = tuple(_parse_section(s, wall) for s in fields.table_list("sections", required=False))
    fields.reject_unknown()
    return Wall(name, origin, u_axis, v_axis, width, height, sections, kind)


def _parse_ceiling(fields: Fields) -> Wall:
    return _parse_wall(fields, "ceiling")


def _parse_section(fields: Fields, wall: Wall) -> Section:
    parse = _parse_floor_spot if wall.kind == "ceiling" else _parse_spot
    spots = tuple(parse(p, wall) for p in fields.table_list("platform_positions"))
    _require_unique(fields, "platform_positions", [p.name for p in spots])
    section = Section(
        name=fields.text("name"),
        wall=wall.name,
        u_mm=fields.interval("u_mm", 0.0, wall.width_mm),
        v_mm=fields.interval("v_mm", 0.0, wall.height_mm),
        lift_heights_mm=_lift_heights(fields, wall),
        platform_positions=spots,
        relief_mm=fields.number("relief_mm", 30.0, low=0.0, high=500.0),
        decoration=fields.get("decoration", None),
        seed=fields.integer("seed", 0, low=0),
    )
    if section.decoration is not None:
        fields.text("decoration")
    fields.reject_unknown()
    return section


def _parse_spot(fields: Fields, wall: Wall) -> PlatformSpot:
    spot = PlatformSpot(
        fields.text("name"),
        fields.number("along_mm", low=0.0, high=wall.width_mm),
        fields.number("distance_mm", low=300.0, high=3000.0),
    )
    fields.reject_unknown()
    return spot


def _parse_floor_spot(fields: Fields, wall: Wall) -> PlatformSpot:
    spot = PlatformSpot(fields.text("name"), floor_mm=tuple(fields.numbers("floor_mm", 2)),  # type: ignore[arg-type]
                        heading_deg=fields.number("heading_deg", 90.0, low=-360.0, high=360.0))
    fields.reject_unknown()
    return spot


def _lift_heights(fields: Fields, wall: Wall) -> tuple[float, ...]:
    """A section's lift heights: the presets for a wall by default; a ceiling must name its own."""
    if wall.kind == "ceiling" and "lift_heights_mm" not in fields.table:
        raise fields.error("lift_heights_mm", "is required for a ceiling section (the extended lift set-up: up to "
                                              f"{MAX_LIFT_MM:.0f} mm)")
    heights = fields.numbers("lift_heights_mm", default=list(DEFAULT_LIFT_HEIGHTS_MM), low=0.0)
    if max(heights) > MAX_LIFT_MM:
        raise fields.error("lift_heights_mm", f"must be at most {MAX_LIFT_MM:.0f} mm (the extended lift set-up), got {list(heights)}")
    return heights


def _colour_exposures(fields: Fields, default: tuple[float, ...]) -> tuple[float, ...]:
    if "colour_exposure_ms" in fields.table:
        raise fields.error("colour_exposure_ms", "was replaced by colour_exposures_ms, a list shortest first, e.g. [150, 600]")
    exposures = fields.numbers("colour_exposures_ms", default=list(default), low=0.01)
    if not exposures or list(exposures) != sorted(set(exposures)) or max(exposures) > 10000.0:
        raise fields.error("colour_exposures_ms", f"must be distinct exposures in ms, shortest first, each <= 10000; got {list(exposures)}")
    return exposures


def _parse_head(fields: Fields) -> HeadSettings:
    d = HeadSettings()
    settings = HeadSettings(
        exposures_ms=fields.numbers("exposures_ms", default=list(d.exposures_ms), low=0.01),
        phase_steps=fields.integer("phase_steps", d.phase_steps, low=3),
        period_px=fields.integer("period_px", d.period_px, low=2),
        complementary=bool(fields.get("complementary", d.complementary)),
        colour_exposures_ms=_colour_exposures(fields, d.colour_exposures_ms),
    )
    fields.reject_unknown()
    return settings


def _parse_lights(fields: Fields) -> LightSettings:
    names = fields.get("colour", list(LIGHT_NAMES))
    allowed = ", ".join(LIGHT_NAMES)
    if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
        raise fields.error("colour", f"must be a list of light names ({allowed})")
    unknown = [n for n in names if n not in LIGHT_NAMES]
    if unknown or len(set(names)) != len(names) or len(names) < 3:
        raise fields.error("colour", f"must name at least three distinct lights of the cell ({allowed}); got {names}")
    fields.reject_unknown()
    return LightSettings(tuple(n for n in LIGHT_NAMES if n in names))


def _parse_safety(fields: Fields) -> SafetySettings:
    settings = SafetySettings(fields.number("clearance_mm", 150.0, low=50.0, high=2000.0))
    fields.reject_unknown()
    return settings


def _require_unique(fields: Fields, key: str, names: list[str]) -> None:
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise fields.error(key, f"names must be unique; repeated: {', '.join(duplicates)}")
