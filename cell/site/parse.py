"""Reading a site file (TOML, schema 1) into a :class:`cell.site.model.Site`, every field
checked, with errors that name file, field and rule."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import cast

import numpy as np

from cell.design import LIGHT_NAMES
from cell.fields import Fields
from cell.site.model import (
    DEFAULT_LIFT_HEIGHTS_MM,
    MAX_LIFT_MM,
    SCHEMA_VERSION,
    HeadSettings,
    LightSettings,
    PlatformSpot,
    SafetySettings,
    Section,
    Site,
    Wall,
)
from cell.site.schema import SiteFileError

REPO_SITES = Path(__file__).resolve().parents[2] / "sites"
DEFAULT_SITE = "demo-cabinet.toml"


def default_site_path() -> Path:
    """sites/demo-cabinet.toml of the working directory, else of the source tree."""
    local = Path("sites") / DEFAULT_SITE
    return local if local.is_file() else REPO_SITES / DEFAULT_SITE


def load_site(path: Path | str) -> Site:
    """Read and validate a site file; raise :class:`SiteFileError` naming file and field."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise SiteFileError(path, "(file)", "does not exist; site files live in sites/") from None
    except tomllib.TOMLDecodeError as exc:
        raise SiteFileError(path, "(syntax)", f"is not valid TOML: {exc}") from None
    return _parse_site(Fields(path, "", data, SiteFileError), path)


def _parse_site(top: Fields, path: Path) -> Site:
    schema = top.integer("schema")
    if schema != SCHEMA_VERSION:
        raise top.error(
            "schema",
            f"must be {SCHEMA_VERSION} (this scancell reads schema {SCHEMA_VERSION}), got {schema}",
        )
    name = top.text("name")
    walls = tuple(_parse_wall(w) for w in top.table_list("walls"))
    ceilings = tuple(_parse_ceiling(c) for c in top.table_list("ceilings", required=False))
    _require_unique(top, "walls and ceilings", [w.name for w in walls + ceilings])
    _require_unique(
        top,
        "walls[*].sections and ceilings[*].sections",
        [s.name for w in walls + ceilings for s in w.sections],
    )
    site = Site(
        name,
        str(path),
        walls,
        _parse_head(top.sub("head")),
        _parse_safety(top.sub("safety")),
        ceilings,
        _parse_lights(top.sub("lights")),
    )
    top.reject_unknown()
    return site


def _parse_wall(fields: Fields, kind: str = "wall") -> Wall:
    name = fields.text("name")
    u_axis, v_axis = fields.unit_vector("u_axis"), fields.unit_vector("v_axis")
    if abs(float(u_axis @ v_axis)) > 1e-6:
        raise fields.error("v_axis", "must be perpendicular to u_axis")
    if kind == "ceiling" and (
        abs(u_axis[2]) > 1e-6 or abs(v_axis[2]) > 1e-6 or np.cross(u_axis, v_axis)[2] > 0
    ):
        raise fields.error(
            "v_axis",
            "a ceiling's u_axis and v_axis must be horizontal, with u x v pointing down into the "
            "room "
            f"(got u {u_axis.tolist()}, v {v_axis.tolist()}: swap or negate v_axis)",
        )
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
    spot = PlatformSpot(
        fields.text("name"),
        floor_mm=cast(tuple[float, float], fields.numbers("floor_mm", 2)),
        heading_deg=fields.number("heading_deg", 90.0, low=-360.0, high=360.0),
    )
    fields.reject_unknown()
    return spot


def _lift_heights(fields: Fields, wall: Wall) -> tuple[float, ...]:
    """A section's lift heights: the presets for a wall by default; a ceiling must name its own."""
    if wall.kind == "ceiling" and "lift_heights_mm" not in fields.table:
        raise fields.error(
            "lift_heights_mm",
            "is required for a ceiling section (the extended lift set-up: up to "
            f"{MAX_LIFT_MM:.0f} mm)",
        )
    heights = fields.numbers("lift_heights_mm", default=list(DEFAULT_LIFT_HEIGHTS_MM), low=0.0)
    if max(heights) > MAX_LIFT_MM:
        raise fields.error(
            "lift_heights_mm",
            f"must be at most {MAX_LIFT_MM:.0f} mm (the extended lift set-up), got {list(heights)}",
        )
    return heights


def _colour_exposures(fields: Fields, default: tuple[float, ...]) -> tuple[float, ...]:
    if "colour_exposure_ms" in fields.table:
        raise fields.error(
            "colour_exposure_ms",
            "was replaced by colour_exposures_ms, a list shortest first, e.g. [150, 600]",
        )
    exposures = fields.numbers("colour_exposures_ms", default=list(default), low=0.01)
    if not exposures or list(exposures) != sorted(set(exposures)) or max(exposures) > 10000.0:
        raise fields.error(
            "colour_exposures_ms",
            f"must be distinct exposures in ms, shortest first, each <= 10000; got "
            f"{list(exposures)}",
        )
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
        raise fields.error(
            "colour",
            f"must name at least three distinct lights of the cell ({allowed}); got {names}",
        )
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
