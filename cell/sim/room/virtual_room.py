"""The virtual room built from a site file: plain walls and ceilings, decorated sections and
artefacts."""

from __future__ import annotations

from dataclasses import dataclass, field

from cell.sim.decoration.wall_section import Decoration
from cell.sim.room.section_surface import DecoratedSection
from cell.sim.room.surfaces import PlainWall, Surface
from cell.site.model import Section, Site, Wall

DECORATIONS = {"demo-cabinet": Decoration.demo_cabinet}
"""Decoration models a site file may name (``decoration = "..."`` in a section)."""


@dataclass
class VirtualRoom:
    """Every surface of the room; artefacts can be added and removed."""

    site: Site
    walls: list[Surface]
    sections: dict[str, DecoratedSection]
    artefacts: dict[str, Surface] = field(default_factory=dict)
    revision: int = 0
    """Counts every place and remove, so that cached renderings know when the room changed."""

    @property
    def surfaces(self) -> list[Surface]:
        return [*self.walls, *self.sections.values(), *self.artefacts.values()]

    def place(self, artefact: Surface) -> None:
        self.artefacts[artefact.name] = artefact
        self.revision += 1

    def remove(self, name: str) -> None:
        if self.artefacts.pop(name, None) is not None:
            self.revision += 1


def _decoration(site: Site, wall: Wall, section: Section) -> Decoration | None:
    if section.decoration is None:
        return None
    if section.decoration not in DECORATIONS:
        known = ", ".join(sorted(DECORATIONS))
        raise ValueError(
            f"{site.path}: section {section.name!r}: decoration {section.decoration!r} "
            f"is unknown (known: {known})"
        )
    width, height = section.size_mm
    decoration = DECORATIONS[section.decoration](section.seed, width_mm=width, height_mm=height)
    if decoration.relief_envelope_mm > section.relief_mm:
        raise ValueError(
            f"{site.path}: section {section.name!r}: relief_mm = {section.relief_mm} "
            f"but the decoration stands out {decoration.relief_envelope_mm:.1f} mm; raise relief_mm"
        )
    return decoration


def build_room(site: Site) -> VirtualRoom:
    walls: list[Surface] = []
    sections: dict[str, DecoratedSection] = {}
    for wall in site.planes:  # walls and ceilings alike
        holes = []
        for section in wall.sections:
            decoration = _decoration(site, wall, section)
            if decoration is not None:
                sections[section.name] = DecoratedSection(
                    section.name, wall.T_room_section(section), decoration
                )
                holes.append((section.u_mm[0], section.u_mm[1], section.v_mm[0], section.v_mm[1]))
        walls.append(PlainWall(wall.name, wall.T_room_wall, (wall.width_mm, wall.height_mm), holes))
    return VirtualRoom(site, walls, sections)
